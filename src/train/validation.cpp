// Validation on held-out revisits with the evaluation engineer's ground truth and metrics.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/train.hpp"

namespace dsc::train {

namespace {
constexpr double kPi = 3.14159265358979323846;

double l2(const std::vector<float>& x, const std::vector<float>& y) { return l2_distance(x.data(), y.data(), x.size()); }
}  // namespace

Trajectory to_trajectory(const SequenceFeatures& seq) {
  Trajectory t;
  t.camera_poses.resize(seq.size(), Eigen::Matrix4d::Identity());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    t.camera_poses[i](0, 3) = seq.positions.at(i).x();
    t.camera_poses[i](2, 3) = seq.positions.at(i).y();
  }
  t.times = seq.times;
  return t;
}

std::vector<std::uint32_t> revisit_queries(const Trajectory& trajectory, const eval::GroundTruthConfig& gt) {
  eval::GroundTruthConfig no_negatives = gt;
  no_negatives.negatives_per_positive = 0;
  const auto pairs = eval::apply_time_rule(eval::generate_pairs(trajectory, no_negatives), trajectory, gt);
  std::set<std::uint32_t> q;
  for (const auto& p : pairs)
    if (p.label == 1) q.insert(p.query);
  return {q.begin(), q.end()};
}

std::vector<std::uint32_t> validation_frames(const Trajectory& trajectory, const eval::GroundTruthConfig& gt,
                                             const std::vector<std::uint32_t>& query_frames, int db_stride) {
  if (db_stride < 1) throw Error("validation: database stride must be at least 1");
  std::set<std::uint32_t> use(query_frames.begin(), query_frames.end());
  const auto n = static_cast<std::uint32_t>(trajectory.size());
  for (std::uint32_t i = 0; i < n; i += static_cast<std::uint32_t>(db_stride)) use.insert(i);
  for (std::uint32_t q : query_frames)
    for (std::uint32_t j = 0; j < q; ++j)
      if (eval::ground_distance(trajectory, q, j) < gt.positive_distance_m) use.insert(j);
  return {use.begin(), use.end()};
}

ValidationSet make_validation_set(SequenceFeatures seq, const eval::GroundTruthConfig& gt,
                                  const std::vector<std::uint32_t>& query_frames, int db_stride) {
  const Trajectory traj = to_trajectory(seq);
  const std::set<std::uint32_t> queries(query_frames.begin(), query_frames.end());
  const std::vector<std::uint32_t> frames = validation_frames(traj, gt, query_frames, db_stride);
  eval::GroundTruthConfig all = gt;
  all.negatives_per_positive = std::numeric_limits<int>::max() / 4;  // keep every negative here
  std::vector<eval::Pair> pairs = eval::apply_time_rule(eval::generate_pairs(traj, all, frames), traj, gt);
  ValidationSet v;
  for (const auto& p : pairs)
    if (queries.count(p.query)) v.pairs.push_back(p);
  v.seq = std::move(seq);
  return v;
}

std::vector<eval::Pair> protocol_validation_pairs(const Trajectory& trajectory, const eval::GroundTruthConfig& gt,
                                                  int stride) {
  if (stride < 1) throw Error("validation: stride must be at least 1");
  std::vector<std::uint32_t> frames;
  for (std::uint32_t i = 0; i < trajectory.size(); i += static_cast<std::uint32_t>(stride)) frames.push_back(i);
  return eval::apply_time_rule(eval::generate_pairs(trajectory, gt, frames), trajectory, gt);
}

eval::PairMetrics validate(const DscMethod& method, const ValidationSet& validation, int threads) {
  if (validation.pairs.empty()) throw Error("validation: no pairs");
  const std::vector<std::uint32_t> frames = eval::frames_of(validation.pairs);
  std::vector<const SegmentFeatures*> ptrs;
  for (std::uint32_t f : frames) ptrs.push_back(&validation.seq.frames.at(f));
  const auto desc = describe_features(method, ptrs, threads);
  std::vector<double> scores;
  std::vector<int> labels;
  for (const auto& p : validation.pairs) {
    const auto a = std::lower_bound(frames.begin(), frames.end(), p.query) - frames.begin();
    const auto b = std::lower_bound(frames.begin(), frames.end(), p.database) - frames.begin();
    scores.push_back(-l2(desc[static_cast<std::size_t>(a)], desc[static_cast<std::size_t>(b)]));
    labels.push_back(p.label);
  }
  return eval::pair_metrics(scores, labels);
}

RemovalSensitivity removal_sensitivity(const DscMethod& method, const std::vector<const SegmentFeatures*>& frames,
                                       const std::vector<double>& rates, const std::vector<double>& wedges_deg,
                                       std::uint64_t seed, int threads) {
  if (frames.empty()) throw Error("removal sensitivity: no frames");
  const std::size_t variants = 1 + rates.size() + wedges_deg.size();
  std::vector<SegmentFeatures> changed;
  changed.reserve(frames.size() * variants);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    changed.push_back(*frames[i]);
    for (std::size_t r = 0; r < rates.size(); ++r) {
      changed.push_back(*frames[i]);
      drop_segments(changed.back(), rates[r], mix_seed(seed, i, 1, r));
    }
    for (std::size_t w = 0; w < wedges_deg.size(); ++w) {
      changed.push_back(*frames[i]);
      const std::uint64_t h = mix_seed(seed, i, 2, w);
      const double start = static_cast<double>(h >> 11) * 0x1.0p-53 * 2 * kPi;
      occlude_sector(changed.back(), start, wedges_deg[w] * kPi / 180.0);
    }
  }
  std::vector<const SegmentFeatures*> ptrs;
  for (const auto& f : changed) ptrs.push_back(&f);
  const auto desc = describe_features(method, ptrs, threads);
  RemovalSensitivity out;
  out.rates = rates;
  out.wedges_deg = wedges_deg;
  out.random_distance.assign(rates.size(), 0.0);
  out.wedge_distance.assign(wedges_deg.size(), 0.0);
  out.frames = frames.size();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    for (std::size_t v = 1; v < variants; ++v) {
      double& sum = v <= rates.size() ? out.random_distance[v - 1] : out.wedge_distance[v - 1 - rates.size()];
      sum += l2(desc[i * variants + v], desc[i * variants]) / static_cast<double>(frames.size());
    }
  }
  return out;
}

}  // namespace dsc::train
