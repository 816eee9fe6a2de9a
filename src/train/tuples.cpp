// Ground-truth relations between training frames and the drawing of tuples.
#include <algorithm>
#include <cmath>
#include <limits>

#include "dsc/error.hpp"
#include "dsc/train.hpp"

namespace dsc::train {

SequenceFeatures join_passes(const std::vector<SequenceFeatures>& passes, const std::string& name) {
  if (passes.empty()) throw Error("join_passes: no passes");
  SequenceFeatures out;
  out.name = name;
  for (const SequenceFeatures& p : passes) {
    if (p.positions.size() != p.size() || p.times.size() != p.size())
      throw Error("join_passes: pass " + p.name + " lacks positions or times for every frame");
    if (!p.frames.empty() && !out.frames.empty() &&
        (p.frames[0].num_sectors != out.frames[0].num_sectors || p.frames[0].num_rings != out.frames[0].num_rings))
      throw Error("join_passes: pass " + p.name + " has another segment grid than " + passes[0].name);
    out.frames.insert(out.frames.end(), p.frames.begin(), p.frames.end());
    out.positions.insert(out.positions.end(), p.positions.begin(), p.positions.end());
    out.times.insert(out.times.end(), p.times.begin(), p.times.end());
  }
  return out;
}

TrainingSet::TrainingSet(const std::vector<SequenceFeatures>* sequences, const TupleConfig& config)
    : sequences_(sequences), config_(config) {
  if (!sequences_ || sequences_->empty()) throw Error("training: no training sequences");
  if (config.num_positives < 1 || config.num_negatives < 1)
    throw Error("training: need at least one positive and one negative per tuple");
  if (config.hard_negatives < 0 || config.hard_negatives > config.num_negatives)
    throw Error("training: hard negatives must lie in [0, number of negatives]");
  if (!(config.positive_distance > 0) || !(config.negative_distance >= config.positive_distance))
    throw Error("training: need 0 < positive distance <= negative distance");
  if (!(config.positive_min_time_s >= 0)) throw Error("training: the positive minimum time gap must be >= 0");
  if (config.near_negatives < 0 || config.hard_negatives + config.near_negatives > config.num_negatives)
    throw Error("training: hard plus near negatives must not exceed the number of negatives");
  if (config.near_negatives > 0 && !(config.near_negative_max > config.negative_distance))
    throw Error("training: the near-negative range must end beyond the negative distance");
  const double p2 = config.positive_distance * config.positive_distance;
  for (std::size_t s = 0; s < sequences_->size(); ++s) {
    const SequenceFeatures& seq = (*sequences_)[s];
    if (seq.positions.size() != seq.size())
      throw Error("training: sequence " + seq.name + " has no positions for every frame");
    if (config.positive_min_time_s > 0 && seq.times.size() != seq.size())
      throw Error("training: sequence " + seq.name + " has no time for every frame (positive minimum time gap)");
    offsets_.push_back(frames_.size());
    const std::size_t n = seq.size();
    for (std::size_t i = 0; i < n; ++i) frames_.push_back({static_cast<int>(s), static_cast<int>(i)});
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<std::size_t> pos;
      for (std::size_t j = 0; j < n; ++j) {
        const long gap = std::labs(static_cast<long>(i) - static_cast<long>(j));
        if (gap < std::max(1, config.min_positive_gap)) continue;
        if (config.positive_min_time_s > 0 && std::abs(seq.times[i] - seq.times[j]) < config.positive_min_time_s)
          continue;
        if ((seq.positions[i] - seq.positions[j]).squaredNorm() < p2) pos.push_back(offsets_.back() + j);
      }
      if (!pos.empty()) queries_.push_back(offsets_.back() + i);
      positives_.push_back(std::move(pos));
    }
  }
  if (queries_.empty())
    throw Error(config.positive_min_time_s > 0
                    ? "training: no frame has a positive at least " + std::to_string(config.positive_min_time_s) +
                          " s away (drives without revisits need a revisit pass)"
                    : "training: no frame has a positive (are the poses right?)");
}

std::size_t TrainingSet::global_index(const FrameRef& r) const {
  return offsets_.at(static_cast<std::size_t>(r.seq)) + static_cast<std::size_t>(r.frame);
}

const SegmentFeatures& TrainingSet::features(const FrameRef& r) const {
  return (*sequences_)[static_cast<std::size_t>(r.seq)].frames.at(static_cast<std::size_t>(r.frame));
}

double TrainingSet::distance(const FrameRef& a, const FrameRef& b) const {
  if (a.seq != b.seq) return std::numeric_limits<double>::infinity();
  const auto& p = (*sequences_)[static_cast<std::size_t>(a.seq)].positions;
  return (p.at(static_cast<std::size_t>(a.frame)) - p.at(static_cast<std::size_t>(b.frame))).norm();
}

bool TrainingSet::is_positive(const FrameRef& a, const FrameRef& b) const {
  if (a.seq != b.seq || std::abs(a.frame - b.frame) < std::max(1, config_.min_positive_gap)) return false;
  if (config_.positive_min_time_s > 0) {
    const auto& t = (*sequences_)[static_cast<std::size_t>(a.seq)].times;
    if (std::abs(t.at(static_cast<std::size_t>(a.frame)) - t.at(static_cast<std::size_t>(b.frame))) <
        config_.positive_min_time_s)
      return false;
  }
  return distance(a, b) < config_.positive_distance;
}

bool TrainingSet::is_negative(const FrameRef& a, const FrameRef& b) const {
  if (a.seq != b.seq) return config_.cross_sequence_negatives;
  return distance(a, b) > config_.negative_distance;
}

FrameRef TrainingSet::random_negative(const FrameRef& q, std::mt19937_64& rng,
                                      const std::vector<FrameRef>& also_far_from) const {
  std::uniform_int_distribution<std::size_t> pick(0, frames_.size() - 1);
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const FrameRef& c = frames_[pick(rng)];
    if (!is_negative(q, c)) continue;
    bool ok = true;
    for (const FrameRef& o : also_far_from) ok = ok && !(o == c) && is_negative(o, c);
    if (ok) return c;
  }
  throw Error("training: found no negative for frame " + std::to_string(q.frame) + " of " +
              (*sequences_)[static_cast<std::size_t>(q.seq)].name +
              " (sequences too short for the negative distance?)");
}

Tuple TrainingSet::make_tuple(std::size_t q, const std::vector<std::size_t>& hard,
                              std::mt19937_64& rng) const {
  Tuple t;
  t.query = frames_.at(q);
  const auto& pos = positives_.at(q);
  if (pos.empty()) throw Error("training: query without positives", Error::Kind::Internal);
  // P positives without replacement where possible; repeated when the query has fewer (harmless
  // for the loss, which uses the closest positive).
  std::vector<std::size_t> order(pos.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < config_.num_positives; ++k)
    t.positives.push_back(frames_[pos[order[static_cast<std::size_t>(k) % order.size()]]]);

  auto taken = [&](const FrameRef& c) {
    return std::find(t.negatives.begin(), t.negatives.end(), c) != t.negatives.end();
  };
  for (std::size_t h : hard) {
    if (static_cast<int>(t.negatives.size()) >= config_.hard_negatives) break;
    const FrameRef& c = frames_.at(h);
    if (is_negative(t.query, c) && !taken(c)) t.negatives.push_back(c);
  }
  if (config_.near_negatives > 0) {
    // The query's own sequence within (negative_distance, near_negative_max]: a uniform draw
    // without replacement (the same stream whatever the hard negatives were).
    const auto& seq = (*sequences_)[static_cast<std::size_t>(t.query.seq)];
    const Eigen::Vector2d& pq = seq.positions.at(static_cast<std::size_t>(t.query.frame));
    const double lo2 = config_.negative_distance * config_.negative_distance;
    const double hi2 = config_.near_negative_max * config_.near_negative_max;
    std::vector<int> near;
    for (std::size_t j = 0; j < seq.size(); ++j) {
      const double d2 = (seq.positions[j] - pq).squaredNorm();
      if (d2 > lo2 && d2 <= hi2) near.push_back(static_cast<int>(j));
    }
    std::shuffle(near.begin(), near.end(), rng);
    const int limit = static_cast<int>(t.negatives.size()) + config_.near_negatives;
    for (int j : near) {
      if (static_cast<int>(t.negatives.size()) >= limit) break;
      const FrameRef c{t.query.seq, j};
      if (!taken(c)) t.negatives.push_back(c);
    }
  }
  for (int attempt = 0; static_cast<int>(t.negatives.size()) < config_.num_negatives; ++attempt) {
    if (attempt > 100000) throw Error("training: fewer distinct negatives than the tuple needs");
    FrameRef c = random_negative(t.query, rng, {});
    if (!taken(c)) t.negatives.push_back(c);
  }
  // neg*: a negative of the query and of every chosen negative (PointNetVLAD picks a frame that
  // is not a neighbour of the query nor of the negatives; here all must be true negatives).
  // When no frame is that far from all of them (tiny data sets), fall back to PointNetVLAD's
  // rule: a negative of the query that is no positive of any negative.
  try {
    t.other = random_negative(t.query, rng, t.negatives);
  } catch (const Error&) {
    std::uniform_int_distribution<std::size_t> pick(0, frames_.size() - 1);
    for (int attempt = 0;; ++attempt) {
      if (attempt > 100000) throw;
      const FrameRef& c = frames_[pick(rng)];
      bool ok = is_negative(t.query, c);
      for (const FrameRef& n : t.negatives) ok = ok && !(n == c) && !is_positive(n, c);
      if (ok) {
        t.other = c;
        break;
      }
    }
  }
  return t;
}

}  // namespace dsc::train
