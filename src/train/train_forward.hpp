#pragma once
// A faster training forward of DscNet (internal torch header): the same function as
// DscNetImpl::forward, with the EdgeConv neighbour max as a custom autograd function.
//
// DscNetImpl::forward builds the [B, N, k, C] gathered tensor with autograd on it (LeakyReLU,
// amax and gather backward over B*N*k*C elements: ~70 % of a training step). Since LeakyReLU is
// monotone, max_j act(p_j - q_i) = act(max_j p_j - q_i) (the identity the fast inference path
// uses); GatherMax computes m_i = max_j p[knn_ij] keeping the arg-max neighbour, and its backward
// scatters the [B, N, C] gradient to those neighbours only. Values are identical to the module's
// forward up to float rounding, gradients too (ties between distinct neighbours aside, which
// have probability zero; repeated padding neighbours are the same row, so they sum the same).
#include <torch/torch.h>

#include "network.hpp"

namespace dsc::train {

// m[b, i, c] = max_j p[b, knn[b, i, j], c]; p [B, N, C] float, knn [B, N, k] int64.
torch::Tensor gather_max(const torch::Tensor& p, const torch::Tensor& knn);

// [B, output_dim] unit descriptors, differentiable w.r.t. the parameters of `net`.
torch::Tensor train_forward(model::DscNetImpl& net, const model::GraphBatch& batch);

}  // namespace dsc::train
