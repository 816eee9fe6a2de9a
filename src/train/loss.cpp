#include "loss.hpp"

#include "dsc/error.hpp"

namespace dsc::train {

torch::Tensor euclidean(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).pow(2).sum(-1) + 1e-12).sqrt();
}

torch::Tensor lazy_quadruplet_loss(const torch::Tensor& q, const torch::Tensor& pos,
                                   const torch::Tensor& neg, const torch::Tensor& other,
                                   const LossConfig& config) {
  if (q.dim() != 2 || pos.dim() != 3 || neg.dim() != 3 || other.dim() != 2 ||
      pos.size(0) != q.size(0) || neg.size(0) != q.size(0) || other.size(0) != q.size(0))
    throw Error("lazy_quadruplet_loss: shapes must be q [B,D], pos [B,P,D], neg [B,N,D], other [B,D]",
                Error::Kind::Internal);
  const torch::Tensor d_pos_all = euclidean(q.unsqueeze(1), pos);  // [B, P]
  torch::Tensor d_pos;
  switch (config.positive) {
    case PositiveChoice::Closest: d_pos = std::get<0>(d_pos_all.min(1)); break;
    case PositiveChoice::Mean: d_pos = d_pos_all.mean(1); break;
    case PositiveChoice::First: d_pos = d_pos_all.select(1, 0); break;
    case PositiveChoice::Farthest: d_pos = std::get<0>(d_pos_all.max(1)); break;
  }
  const torch::Tensor d_neg = euclidean(q.unsqueeze(1), neg);        // [B, N]
  const torch::Tensor d_other = euclidean(other.unsqueeze(1), neg);  // [B, N]
  const torch::Tensor first =
      std::get<0>(torch::clamp_min(config.alpha + d_pos.unsqueeze(1) - d_neg, 0.0).max(1));
  const torch::Tensor second =
      std::get<0>(torch::clamp_min(config.beta + d_pos.unsqueeze(1) - d_other, 0.0).max(1));
  return first + second;
}

}  // namespace dsc::train
