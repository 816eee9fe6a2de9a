#include "dsc/loop_closure.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "dsc/error.hpp"

namespace dsc {

std::vector<float> pack_descriptor(const Descriptor& d) {
  std::vector<float> p{float(d.rows), float(d.cols), float(d.values.size()), float(d.aux.size())};
  p.insert(p.end(), d.values.begin(), d.values.end());
  p.insert(p.end(), d.aux.begin(), d.aux.end());
  return p;
}

Descriptor unpack_descriptor(const std::vector<float>& p, const float* key, std::size_t dim) {
  Descriptor d;
  d.key.assign(key, key + dim);
  if (p.empty()) return d;
  const auto nv = p.size() >= 4 ? std::size_t(p[2]) : 0, na = p.size() >= 4 ? std::size_t(p[3]) : 0;
  if (p.size() < 4 || p.size() != 4 + nv + na) throw Error("loop closure: a stored descriptor payload is malformed");
  d.rows = std::uint32_t(p[0]);
  d.cols = std::uint32_t(p[1]);
  d.values.assign(p.begin() + 4, p.begin() + 4 + std::ptrdiff_t(nv));
  d.aux.assign(p.begin() + 4 + std::ptrdiff_t(nv), p.end());
  return d;
}

LoopSummary summarise_loops(const std::vector<LoopOutcome>& o, double threshold) {
  LoopSummary s;
  std::vector<const LoopOutcome*> ranked;
  for (const auto& x : o) {
    ++s.frames;
    s.revisits += x.has_revisit;
    if (!std::isfinite(x.distance)) continue;
    ranked.push_back(&x);
    if (x.distance <= threshold) {
      ++s.reported;
      s.correct += x.correct;
    }
  }
  std::sort(ranked.begin(), ranked.end(),
            [](const LoopOutcome* a, const LoopOutcome* b) { return a->distance < b->distance; });
  std::size_t tp = 0;
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    tp += ranked[i]->correct;
    if (i + 1 < ranked.size() && ranked[i + 1]->distance == ranked[i]->distance) continue;  // ties together
    const double p = double(tp) / double(i + 1);
    const double r = s.revisits ? double(tp) / double(s.revisits) : 0.0;
    const double f1 = p + r > 0 ? 2 * p * r / (p + r) : 0.0;
    if (f1 > s.best_f1) {
      s.best_f1 = f1;
      s.best_threshold = ranked[i]->distance;
      s.best_precision = p;
      s.best_recall = r;
    }
  }
  return s;
}

LoopClosure::LoopClosure(MethodPtr method, LoopClosureConfig config, std::optional<Database> map)
    : method_(std::move(method)), config_(config), db_(std::move(map)) {
  if (!method_) throw Error("loop closure: no method", Error::Kind::Internal);
  traits_ = method_->retrieval();
  if (!db_) return;
  for (std::size_t i = 0; i < db_->size(); ++i) {
    const Entry e = db_->entry(i);
    index_of_[e.frame] = i;
    time_.push_back(e.time);
    has_pose_.push_back(e.pose.has_value());
    xz_.push_back(e.pose ? Eigen::Vector2d((*e.pose)(0, 3), (*e.pose)(2, 3)) : Eigen::Vector2d::Zero());
    if (!traits_.key_is_final) stored_.push_back(unpack_descriptor(db_->payload(i), db_->key(i), db_->dim()));
  }
}

const Database& LoopClosure::database() const {
  if (!db_) throw Error("loop closure: the map is empty (no frame processed yet)", Error::Kind::BadInput);
  return *db_;
}

std::optional<FrameId> LoopClosure::last_frame() const {
  if (!db_ || db_->size() == 0) return std::nullopt;
  FrameId m = db_->frame(0);
  for (std::size_t i = 1; i < db_->size(); ++i) m = std::max(m, db_->frame(i));
  return m;
}

std::optional<double> LoopClosure::last_time() const {
  if (time_.empty()) return std::nullopt;
  return *std::max_element(time_.begin(), time_.end());
}

std::optional<LoopMatch> LoopClosure::process(Descriptor d, FrameId id, double time,
                                              const std::optional<Eigen::Matrix4d>& camera_pose) {
  if (d.key.empty()) throw Error("loop closure: method " + method_->name() + " gives no retrieval key");
  if (!db_) db_.emplace(d.key.size());
  if (d.key.size() != db_->dim()) {
    throw Error("loop closure: the map holds " + std::to_string(db_->dim()) + "-d keys, method " + method_->name() +
                " gives " + std::to_string(d.key.size()) + "-d (a map of another method?)");
  }
  auto sim = [&](FrameId f) { return method_->similarity(d, stored_.at(index_of_.at(f))); };
  const auto keys = method_->query_keys(d);
  for (const auto& k : keys)
    if (k.size() != db_->dim())
      throw Error("loop closure: method " + method_->name() + " gives a query key of " + std::to_string(k.size()) +
                  " values for a map of " + std::to_string(db_->dim()) + "-d keys");
  const auto best = retrieve(*db_, keys, 1, traits_, sim, time, config_.exclude_seconds);
  std::optional<LoopMatch> out;
  if (!best.empty()) {
    LoopMatch m;
    m.query = id;
    m.match = best[0].frame;
    m.match_index = best[0].index;
    m.distance = -best[0].score;
    m.reported = m.distance <= config_.threshold;
    if (m.match_index < stored_.size()) m.yaw = method_->relative_yaw(d, stored_[m.match_index]);
    out = m;
  }
  if (camera_pose) {
    const Eigen::Vector2d xz((*camera_pose)(0, 3), (*camera_pose)(2, 3));
    LoopOutcome o;
    const double tlim = time - config_.exclude_seconds;
    for (std::size_t j = 0; j < xz_.size() && !o.has_revisit; ++j) {
      o.has_revisit = has_pose_[j] && time_[j] <= tlim && (xz_[j] - xz).norm() < config_.positive_distance_m;
    }
    if (out) {
      o.distance = out->distance;
      o.correct = has_pose_[out->match_index] && (xz_[out->match_index] - xz).norm() < config_.positive_distance_m;
    }
    outcomes_.push_back(o);
  }
  // Join the map.
  const std::size_t idx =
      db_->add(d.key, id, time, camera_pose, traits_.key_is_final ? std::vector<float>{} : pack_descriptor(d));
  index_of_[id] = idx;
  time_.push_back(time);
  has_pose_.push_back(camera_pose.has_value());
  xz_.push_back(camera_pose ? Eigen::Vector2d((*camera_pose)(0, 3), (*camera_pose)(2, 3)) : Eigen::Vector2d::Zero());
  if (!traits_.key_is_final) stored_.push_back(std::move(d));
  return out;
}

}  // namespace dsc
