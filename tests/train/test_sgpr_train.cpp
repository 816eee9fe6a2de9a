// SGPR's trainer: the LibTorch network computes the plain forward's function (folded batch
// norms, the same kNN), a short run on hand-made graphs learns to tell two places apart, and
// what training refuses.
#include <gtest/gtest.h>

#include "dsc/error.hpp"
#include "dsc/sgpr_train.hpp"

using namespace dsc;
using namespace dsc::sgpr;

namespace {

// A place: nodes of classes and positions drawn from `seed`, the frame moved by `dx` along x.
std::vector<Node> place(std::uint64_t seed, float dx, int n = 20) {
  std::vector<Node> g;
  std::uint64_t s = seed * 0x9e3779b97f4a7c15ULL + 1;
  auto next = [&] { s ^= s << 13, s ^= s >> 7, s ^= s << 17; return static_cast<float>(s % 10000) / 10000.f; };
  for (int i = 0; i < n; ++i) {
    Node node;
    node.cls = static_cast<int>(next() * kNodeClasses) % kNodeClasses;
    node.centroid = {40 * next() - 20 - dx, 40 * next() - 20, 3 * next() - 1.5f};
    node.points = 100;
    g.push_back(node);
  }
  return g;
}

}  // namespace

TEST(SgprTrain, TorchForwardIsThePlainForward) {
  SgprMethod r = SgprMethod::random_init(21);
  auto t = r.tensors();
  for (auto& x : t) {  // biases too, so that every term is exercised; a head small enough not to saturate
    if (x.shape.size() == 1)
      for (std::size_t i = 0; i < x.data.size(); ++i) x.data[i] = 0.002f * static_cast<float>(i % 7) - 0.006f;
    if (x.name == "ntn.weight" || x.name == "ntn.block")
      for (auto& v : x.data) v *= 0.002f;
  }
  const SgprMethod m(r.config(), t);
  for (const auto& [a, b] : {std::pair{place(1, 0), place(1, 1.5f)}, std::pair{place(2, 0), place(3, 0, 35)},
                             std::pair{std::vector<Node>{}, place(4, 0)}}) {
    const double torch = torch_pair_score(m, a, b);
    const double plain = m.pair_score(m.embed(a), m.embed(b));
    EXPECT_NEAR(torch, plain, 1e-4 * std::max(1e-3, plain));
    EXPECT_GT(plain, 0.01);  // not saturated: the comparison means something
    EXPECT_LT(plain, 0.99);
  }
}

TEST(SgprTrain, AShortRunTellsTwoPlacesApart) {
  // Two drives along x, frames 1 m apart: positives within 3 m, negatives beyond 20 m.
  GraphSet set;
  for (std::uint32_t d = 0; d < 2; ++d)
    for (std::uint32_t i = 0; i < 60; ++i) {
      const float x = static_cast<float>(i);
      // The world: a place every 30 m, seen from the frame's position.
      set.add(d, i, Eigen::Vector3d(x, 0, 0), {place(10 * d + i / 30, x - 30.f * static_cast<float>(i / 30))});
    }
  SgprTrainConfig c;
  c.steps_per_checkpoint = 40;
  c.max_checkpoints = 3;
  c.batch = 8;
  c.jitter = 0.01;
  std::vector<double> losses;
  const auto result = train_sgpr(c, set, [](const SgprMethod& m) {
    return m.graph_similarity(place(0, 0), place(0, 1)) - m.graph_similarity(place(0, 0), place(1, 0));
  }, [&](const SgprCheckpoint& cp) { losses.push_back(cp.loss); });
  ASSERT_EQ(result.checkpoints.size(), 4u);
  EXPECT_LT(losses.back(), losses[1]);
  const SgprMethod& m = result.best_model;
  EXPECT_GT(m.graph_similarity(place(0, 0), place(0, 1)), m.graph_similarity(place(0, 0), place(1, 0)));
}

TEST(SgprTrain, RefusesWhatItCannotTrainOn) {
  GraphSet set;
  set.add(0, 0, Eigen::Vector3d::Zero(), {place(1, 0)});
  set.add(0, 1, Eigen::Vector3d(50, 0, 0), {place(2, 0)});
  EXPECT_THROW(train_sgpr(SgprTrainConfig{}, set, {}), Error);  // no positive
  SgprTrainConfig c;
  c.batch = 1;
  EXPECT_THROW(train_sgpr(c, set, {}), Error);
  EXPECT_THROW(set.add(0, 2, Eigen::Vector3d::Zero(), {}), Error);
}
