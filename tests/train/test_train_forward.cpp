// The training forward (custom GatherMax autograd) computes the model's function and gradients.
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "network.hpp"
#include "train_forward.hpp"

namespace {

dsc::model::GraphBatch random_batch(int B, int N, int k, std::uint64_t seed) {
  torch::manual_seed(seed);
  dsc::model::GraphBatch b;
  b.euclidean = torch::randn({B, N, 3});
  b.eigen = torch::randn({B, N, 3});
  b.mask = torch::ones({B, N}, torch::kBool);
  b.mask.index_put_({0, torch::indexing::Slice(N - 3, N)}, false);  // some padding
  b.knn_euclidean = torch::randint(0, N, {B, N, k}, torch::kInt64);
  b.knn_eigen = torch::randint(0, N, {B, N, k}, torch::kInt64);
  // A repeated neighbour (as the graph builder pads with) must sum like amax's split gradient.
  b.knn_euclidean.index_put_({0, 0, 1}, b.knn_euclidean.index({0, 0, 2}));
  return b;
}

TEST(TrainForward, GatherMaxMatchesGatherAmax) {
  torch::manual_seed(3);
  auto p = torch::randn({2, 7, 5}, torch::requires_grad());
  auto knn = torch::randint(0, 7, {2, 7, 3}, torch::kInt64);
  knn.index_put_({1, 2, 0}, knn.index({1, 2, 1}));
  auto p2 = p.detach().clone().set_requires_grad(true);
  const auto m = dsc::train::gather_max(p, knn);
  const auto idx = knn.reshape({2, 21, 1}).expand({2, 21, 5});
  const auto ref = p2.gather(1, idx).reshape({2, 7, 3, 5}).amax(2);
  EXPECT_TRUE(torch::equal(m, ref));
  const auto w = torch::randn({2, 7, 5});
  (m * w).sum().backward();
  (ref * w).sum().backward();
  EXPECT_TRUE(torch::allclose(p.grad(), p2.grad(), 1e-6, 1e-6));
}

dsc::NetworkConfig small_config(dsc::EdgeFrame frame) {
  dsc::NetworkConfig c;
  c.euclidean_frame = frame;
  c.k_euclidean = c.k_eigen = 5;
  c.euclidean_widths = {8, 12};
  c.eigen_widths = {6};
  c.netvlad_clusters = 4;
  c.output_dim = 16;
  return c;
}

void expect_same_values_and_gradients(const dsc::NetworkConfig& c, const dsc::model::GraphBatch& batch) {
  dsc::model::DscNet a(c), b(c);
  a->reset_parameters(11);
  b->reset_parameters(11);
  const auto da = a->forward(batch);
  const auto db = dsc::train::train_forward(*b, batch);
  EXPECT_TRUE(torch::allclose(da, db, 1e-5, 1e-6));
  {
    torch::NoGradGuard ng;
    EXPECT_TRUE(torch::allclose(a->forward_reference(batch), da, 1e-5, 1e-6));
  }
  const auto w = torch::randn(da.sizes());
  (da * w).sum().backward();
  (db * w).sum().backward();
  auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& item : pa) {
    const auto& ga = item.value().grad();
    const auto& gb = pb[item.key()].grad();
    ASSERT_TRUE(ga.defined() && gb.defined()) << item.key();
    EXPECT_TRUE(torch::allclose(ga, gb, 1e-4, 1e-6)) << item.key() << " max diff "
                                                     << (ga - gb).abs().max().item<float>();
  }
}

class TrainForward : public ::testing::TestWithParam<dsc::EdgeFrame> {};

TEST_P(TrainForward, SameValuesAndGradientsAsTheModule) {
  expect_same_values_and_gradients(small_config(GetParam()), random_batch(3, 20, 5, 4));
}

TEST(TrainForward, SameWithTheSegmentHeightInput) {
  dsc::NetworkConfig c = small_config(dsc::EdgeFrame::Sensor);
  c.max_height_unit = 2.f;
  c.layout_sectors = 4;
  c.layout_rings = 2;
  c.layout_width = 3;
  auto batch = random_batch(3, 20, 5, 4);
  batch.height = torch::randn({3, 20, 1});
  expect_same_values_and_gradients(c, batch);
  // The height is an input: other heights, other descriptors.
  dsc::model::DscNet net(c);
  net->reset_parameters(11);
  torch::NoGradGuard ng;
  const auto d = net->forward(batch);
  batch.height = batch.height + 0.5f;
  EXPECT_GT((net->forward(batch) - d).abs().max().item<float>(), 1e-3f);
}

std::string frame_name(const ::testing::TestParamInfo<dsc::EdgeFrame>& p) { return dsc::to_string(p.param); }
INSTANTIATE_TEST_SUITE_P(Frames, TrainForward, ::testing::Values(dsc::EdgeFrame::Sensor, dsc::EdgeFrame::Polar),
                         frame_name);

}  // namespace
