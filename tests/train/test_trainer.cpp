// The trainer on a tiny synthetic world: training lowers the loss on fixed tuples, an interrupted
// and resumed run is bit-identical to an uninterrupted one, the outputs exist.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "dsc/atomic_file.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"
#include "dsc/segmentation.hpp"
#include "dsc/train.hpp"
#include "loss.hpp"
#include "network.hpp"
#include "test_data.hpp"

namespace {

using namespace dsc::train;

// A small network and segmentation so that a step takes milliseconds.
dsc::NetworkConfig tiny_network() {
  dsc::NetworkConfig c;
  c.features.segmentation.num_sectors = 12;
  c.features.segmentation.num_rings = 4;
  c.features.segmentation.max_range = 20.0;
  c.k_euclidean = 4;
  c.k_eigen = 4;
  c.euclidean_widths = {8};
  c.eigen_widths = {8};
  c.netvlad_clusters = 4;
  c.output_dim = 16;
  return c;
}

// A world of landmarks (position + eigenvalue triple) along a corridor; the "scan" at x sees
// the landmarks within range, relative to x, one node per segment (the first landmark in it).
struct World {
  std::vector<Eigen::Vector3f> pos;
  std::vector<Eigen::Vector3f> eig;
  explicit World(std::uint64_t seed, float length) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> ux(-25.f, length + 25.f), uy(-15.f, 15.f), uz(-1.f, 3.f),
        ue(0.01f, 2.f);
    for (int i = 0; i < static_cast<int>(length * 3); ++i) {
      pos.emplace_back(ux(rng), uy(rng), uz(rng));
      Eigen::Vector3f e(ue(rng), ue(rng), ue(rng));
      std::sort(e.data(), e.data() + 3, std::greater<float>());
      eig.push_back(e);
    }
  }
  dsc::SegmentFeatures scan(const dsc::SegmentationConfig& sc, float x, float y) const {
    dsc::SegmentFeatures f = dsc::SegmentFeatures::empty(sc.num_sectors, sc.num_rings);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      const Eigen::Vector3f r = pos[i] - Eigen::Vector3f(x, y, 0.f);
      const auto s = dsc::segment_of(r.x(), r.y(), sc);
      if (s == dsc::kNoSegment || f.mask[static_cast<std::size_t>(s)]) continue;
      const auto u = static_cast<std::size_t>(s);
      f.mask[u] = 1;
      f.counts[u] = 10;
      for (std::size_t k = 0; k < 3; ++k) {
        f.centroids[3 * u + k] = r[static_cast<Eigen::Index>(k)];
        f.eigenvalues[3 * u + k] = eig[i][static_cast<Eigen::Index>(k)];
      }
    }
    return f;
  }
};

// A drive of n frames along x, 1 m apart, in its own world.
SequenceFeatures drive(const std::string& name, std::uint64_t seed, int n, const dsc::NetworkConfig& nc) {
  const World w(seed, static_cast<float>(n));
  SequenceFeatures s;
  s.name = name;
  for (int i = 0; i < n; ++i) {
    s.frames.push_back(w.scan(nc.features.segmentation, static_cast<float>(i), 0.f));
    s.positions.emplace_back(i, 0.0);
    s.times.push_back(0.1 * i);
  }
  return s;
}

TrainConfig tiny_config(const dsc::NetworkConfig& nc, const std::filesystem::path& out) {
  TrainConfig c;
  c.network = nc;
  c.tuples.num_positives = 2;
  c.tuples.num_negatives = 3;
  c.tuples.hard_negatives = 1;
  c.epochs = 3;
  c.tuples_per_epoch = 12;
  c.tuples_per_step = 3;
  c.learning_rate = 3e-3;
  c.mining_pool = 20;
  c.hard_from_epoch = 1;
  c.threads = 1;
  c.seed = 5;
  c.out_dir = out;
  return c;
}

// Mean loss of `method` over fixed tuples (no augmentation).
double fixed_tuple_loss(const dsc::DscMethod& m, const TrainingSet& set, const LossConfig& lc) {
  std::mt19937_64 rng(99);
  double sum = 0;
  int n = 0;
  for (std::size_t qi = 0; qi < set.queries().size(); qi += 3) {
    const Tuple t = set.make_tuple(set.queries()[qi], {}, rng);
    std::vector<const dsc::SegmentFeatures*> f{&set.features(t.query)};
    for (const auto& p : t.positives) f.push_back(&set.features(p));
    for (const auto& p : t.negatives) f.push_back(&set.features(p));
    f.push_back(&set.features(t.other));
    const auto d = describe_features(m, f, 1);
    std::vector<float> flat;
    for (const auto& v : d) flat.insert(flat.end(), v.begin(), v.end());
    const auto D = static_cast<long>(d[0].size());
    const long P = static_cast<long>(t.positives.size()), N = static_cast<long>(t.negatives.size());
    auto all = torch::from_blob(flat.data(), {1, 2 + P + N, D}, torch::kFloat32).clone();
    sum += lazy_quadruplet_loss(all.select(1, 0), all.slice(1, 1, 1 + P), all.slice(1, 1 + P, 1 + P + N),
                                all.select(1, 1 + P + N), lc)
               .item<double>();
    ++n;
  }
  return sum / n;
}

TEST(Trainer, TrainingLowersTheLossOnFixedTuples) {
  const auto nc = tiny_network();
  std::vector<SequenceFeatures> data{drive("a", 1, 60, nc), drive("b", 2, 40, nc)};
  const auto out = dsc::test::temp_dir("trainer_lower");
  TrainConfig c = tiny_config(nc, out);
  c.augment.yaw_probability = 0;
  c.augment.occlusion_probability = 0;
  c.epochs = 4;
  c.tuples_per_epoch = 24;
  const TrainingSet set(&data, c.tuples);

  dsc::model::DscNet init(nc);
  init->reset_parameters(c.seed);
  const double before = fixed_tuple_loss(dsc::model::make_method(*init), set, c.loss);
  const TrainResult r = train(c, data, nullptr);
  ASSERT_EQ(r.epochs.size(), 4u);
  const double after = fixed_tuple_loss(dsc::DscMethod::load(r.last_model), set, c.loss);
  EXPECT_LT(after, 0.7 * before) << "before " << before << " after " << after;
  EXPECT_TRUE(std::filesystem::exists(out / "train_log.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "train_curve.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "best.dscm"));
  for (const auto& e : r.epochs) {
    EXPECT_GT(e.tuples_per_s, 0);
    EXPECT_TRUE(std::isfinite(e.loss));
  }
}

TEST(Trainer, ResumeIsBitIdentical) {
  const auto nc = tiny_network();
  std::vector<SequenceFeatures> data{drive("a", 3, 50, nc), drive("b", 4, 40, nc)};
  // Validation: a drive out and back (frames 0..49 out, 50..99 back), one second apart.
  SequenceFeatures loop = drive("v", 6, 50, nc);
  {
    const World w(6, 50.f);
    for (int i = 50; i < 100; ++i) {
      const float x = static_cast<float>(99 - i) + 0.3f;
      loop.frames.push_back(w.scan(nc.features.segmentation, x, 0.5f));
      loop.positions.emplace_back(x, 0.5);
    }
    for (int i = 0; i < 100; ++i) loop.times.push_back(0.1 * i);
    loop.times.resize(100);
    for (int i = 0; i < 100; ++i) loop.times[static_cast<std::size_t>(i)] = i;
  }
  std::vector<std::uint32_t> queries;
  for (std::uint32_t q = 80; q < 100; ++q) queries.push_back(q);
  const ValidationSet val = make_validation_set(loop, {}, queries, 4);
  ASSERT_FALSE(val.pairs.empty());

  const auto out_a = dsc::test::temp_dir("trainer_resume_a");
  const auto out_b = dsc::test::temp_dir("trainer_resume_b");
  TrainConfig a = tiny_config(nc, out_a);
  const TrainResult ra = train(a, data, &val);
  ASSERT_EQ(ra.epochs.size(), 3u);
  EXPECT_GE(ra.epochs.back().val_f1, 0.0);

  TrainConfig b = tiny_config(nc, out_b);
  b.stop_after_epochs = 1;
  const TrainResult rb1 = train(b, data, &val);
  ASSERT_EQ(rb1.epochs.size(), 1u);
  b.stop_after_epochs = 0;
  b.resume = true;
  const TrainResult rb = train(b, data, &val);
  ASSERT_EQ(rb.epochs.size(), 3u);
  EXPECT_EQ(dsc::read_file(out_a / "last.dscm"), dsc::read_file(out_b / "last.dscm"));
  EXPECT_EQ(dsc::read_file(out_a / "best.dscm"), dsc::read_file(out_b / "best.dscm"));
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(ra.epochs[e].loss, rb.epochs[e].loss);
    EXPECT_EQ(ra.epochs[e].val_f1, rb.epochs[e].val_f1);
  }
  EXPECT_EQ(ra.best_epoch, rb.best_epoch);

  // A checkpoint of another configuration is refused.
  TrainConfig other = b;
  other.learning_rate = 1e-2;
  EXPECT_THROW(train(other, data, &val), dsc::Error);
}

TEST(Trainer, WeightAverageIsTheMeanOfTheLastEpochsAndResumes) {
  const auto nc = tiny_network();
  std::vector<SequenceFeatures> data{drive("a", 7, 50, nc), drive("b", 8, 40, nc)};
  const auto out_a = dsc::test::temp_dir("trainer_average_a");
  const auto out_b = dsc::test::temp_dir("trainer_average_b");
  TrainConfig a = tiny_config(nc, out_a);
  a.average_last = 2;  // epochs 2 and 3 of 3
  // Interrupted inside the window (after epoch 2) and resumed.
  TrainConfig b = tiny_config(nc, out_b);
  b.average_last = 2;
  b.stop_after_epochs = 2;
  const TrainResult rb1 = train(b, data, nullptr);
  ASSERT_EQ(rb1.epochs.size(), 2u);
  EXPECT_EQ(rb1.epochs[0].averaged, 0);
  EXPECT_EQ(rb1.epochs[1].averaged, 1);
  const dsc::model::DscNet w2 = dsc::model::load_network(out_b / "last.dscm");
  // One epoch averaged: the average is that epoch's weights.
  EXPECT_EQ(dsc::read_file(out_b / "average.dscm"), dsc::read_file(out_b / "last.dscm"));
  b.stop_after_epochs = 0;
  b.resume = true;
  const TrainResult rb = train(b, data, nullptr);
  const TrainResult ra = train(a, data, nullptr);
  ASSERT_EQ(ra.epochs.size(), 3u);
  EXPECT_EQ(ra.epochs.back().averaged, 2);
  EXPECT_EQ(ra.average_model, out_a / "average.dscm");
  EXPECT_EQ(dsc::read_file(out_a / "average.dscm"), dsc::read_file(out_b / "average.dscm"));
  // The average is (w2 + w3) / 2, parameter by parameter.
  const dsc::model::DscNet w3 = dsc::model::load_network(out_a / "last.dscm");
  const dsc::model::DscNet avg = dsc::model::load_network(out_a / "average.dscm");
  auto p2 = w2->named_parameters(), p3 = w3->named_parameters();
  double max_diff = 0, max_step = 0;
  for (const auto& p : avg->named_parameters()) {
    const torch::Tensor mean = (*p2.find(p.key()) + *p3.find(p.key())) / 2;
    max_diff = std::max(max_diff, (p.value() - mean).abs().max().item<double>());
    max_step = std::max(max_step, (*p3.find(p.key()) - *p2.find(p.key())).abs().max().item<double>());
  }
  EXPECT_LT(max_diff, 1e-6);
  EXPECT_GT(max_step, 1e-4);  // the two epochs differ, so the mean is not either of them
  // A window longer than the run is refused.
  a.average_last = 4;
  EXPECT_THROW(train(a, data, nullptr), dsc::Error);
}

TEST(RemovalSensitivity, ZeroRemovalIsZeroAndTheValuesAreTheDescriptorDistances) {
  const dsc::NetworkConfig nc = tiny_network();
  const dsc::DscMethod m = dsc::DscMethod::random_init(3, nc);
  const SequenceFeatures s = drive("d", 4, 6, nc);
  std::vector<const dsc::SegmentFeatures*> frames;
  for (const auto& f : s.frames) frames.push_back(&f);
  const RemovalSensitivity r = removal_sensitivity(m, frames, {0.0, 0.5, 1.0}, {0.0, 360.0}, 11, 1);
  ASSERT_EQ(r.random_distance.size(), 3u);
  ASSERT_EQ(r.wedge_distance.size(), 2u);
  EXPECT_EQ(r.frames, 6u);
  // Nothing removed: the same descriptor.
  EXPECT_EQ(r.random_distance[0], 0.0);
  EXPECT_EQ(r.wedge_distance[0], 0.0);
  // Everything removed (rate 1 or a full-circle wedge): the distance to the empty scan's
  // descriptor, computed here by hand.
  const auto empty = m.describe_features(dsc::SegmentFeatures::empty(nc.features.segmentation.num_sectors,
                                                                     nc.features.segmentation.num_rings));
  double expect = 0;
  for (const auto* f : frames) {
    const auto d = m.describe_features(*f);
    double sq = 0;
    for (std::size_t c = 0; c < d.values.size(); ++c)
      sq += (double(d.values[c]) - empty.values[c]) * (double(d.values[c]) - empty.values[c]);
    expect += std::sqrt(sq) / 6.0;
  }
  EXPECT_NEAR(r.random_distance[2], expect, 1e-6);
  EXPECT_NEAR(r.wedge_distance[1], expect, 1e-6);
  EXPECT_GT(r.random_distance[1], 0.0);
  // Seeded: the same call gives the same numbers, another seed another half.
  const RemovalSensitivity again = removal_sensitivity(m, frames, {0.0, 0.5, 1.0}, {0.0, 360.0}, 11, 1);
  EXPECT_EQ(again.random_distance, r.random_distance);
  const RemovalSensitivity other = removal_sensitivity(m, frames, {0.5}, {}, 12, 1);
  EXPECT_NE(other.random_distance[0], r.random_distance[1]);
}

}  // namespace
