#pragma once
// The lazy quadruplet loss (paper, Sec. III-C, after PointNetVLAD), internal torch header.
//
//   L = max_j [(alpha + |q - p| - |q - n_j|)_+] + max_k [(beta + |q - p| - |n* - n_k|)_+]
//
// |.| is the Euclidean distance (not squared: the paper's wording; PointNetVLAD's code squares).
// The paper writes "the" positive; with P positives we use the closest one (PointNetVLAD's
// best_pos_distance), or their mean distance / the first one (PositiveChoice).
#include <torch/torch.h>

#include "dsc/train.hpp"

namespace dsc::train {

// q [B, D], pos [B, P, D], neg [B, N, D], other [B, D] -> per-tuple losses [B].
torch::Tensor lazy_quadruplet_loss(const torch::Tensor& q, const torch::Tensor& pos,
                                   const torch::Tensor& neg, const torch::Tensor& other,
                                   const LossConfig& config);

// Euclidean distance along the last dimension, differentiable at 0 (sqrt(s + 1e-12)).
torch::Tensor euclidean(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace dsc::train
