#include "dsc/loop_closure.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include <Eigen/LU>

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
  if (key) d.key.assign(key, key + dim);
  if (p.empty()) return d;
  const auto nv = p.size() >= 4 ? std::size_t(p[2]) : 0, na = p.size() >= 4 ? std::size_t(p[3]) : 0;
  if (p.size() < 4 || p.size() != 4 + nv + na) throw Error("loop closure: a stored descriptor payload is malformed");
  d.rows = std::uint32_t(p[0]);
  d.cols = std::uint32_t(p[1]);
  d.values.assign(p.begin() + 4, p.begin() + 4 + std::ptrdiff_t(nv));
  d.aux.assign(p.begin() + 4 + std::ptrdiff_t(nv), p.end());
  return d;
}

namespace {
constexpr float kSectioned = -1.0f;  // first float of a payload with geometry (rows are never < 0)
}  // namespace

std::vector<float> pack_entry(const Descriptor* d, const FrameGeometry* g) {
  if (!g) return d ? pack_descriptor(*d) : std::vector<float>{};
  const std::vector<float> dp = d ? pack_descriptor(*d) : std::vector<float>{};
  const bool has_yaw = !g->yaw.empty() || !g->yaw.aux.empty();
  const std::vector<float> yp = has_yaw ? pack_descriptor(g->yaw) : std::vector<float>{};
  std::vector<float> p{kSectioned, float(dp.size())};
  p.reserve(6 + g->yaw.key.size() + dp.size() + std::size_t(g->scan.size()) + yp.size());
  p.insert(p.end(), dp.begin(), dp.end());
  p.push_back(float(g->scan.size()));
  p.insert(p.end(), g->scan.data(), g->scan.data() + g->scan.size());
  p.push_back(float(yp.size()));
  p.insert(p.end(), yp.begin(), yp.end());
  p.push_back(float(g->yaw.key.size()));
  p.insert(p.end(), g->yaw.key.begin(), g->yaw.key.end());
  return p;
}

UnpackedEntry unpack_entry(const std::vector<float>& p, const float* key, std::size_t dim) {
  UnpackedEntry u;
  if (p.empty() || p[0] != kSectioned) {
    if (!p.empty()) u.descriptor = unpack_descriptor(p, key, dim);
    return u;
  }
  const auto bad = [] { return Error("loop closure: a stored map entry's payload is malformed"); };
  std::size_t at = 1;
  auto section = [&]() {
    if (at >= p.size() || !(p[at] >= 0.0f)) throw bad();
    const std::size_t n = std::size_t(p[at]);
    if (p.size() - at - 1 < n) throw bad();
    std::vector<float> v(p.begin() + std::ptrdiff_t(at + 1), p.begin() + std::ptrdiff_t(at + 1 + n));
    at += 1 + n;
    return v;
  };
  const auto dp = section(), scan = section(), yp = section(), yk = section();
  if (at != p.size() || scan.size() % 3) throw bad();
  if (!dp.empty()) u.descriptor = unpack_descriptor(dp, key, dim);
  FrameGeometry g;
  g.scan = Eigen::Map<const Scan>(scan.data(), 3, Eigen::Index(scan.size() / 3));
  if (!yp.empty()) g.yaw = unpack_descriptor(yp, yk.data(), yk.size());
  u.geometry = std::move(g);
  return u;
}

namespace {
double l2(const float* a, const float* b, std::size_t n) {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(s);
}

// CPU seconds of the calling thread.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
}  // namespace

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
      s.correct_at_revisits += x.correct && x.has_revisit;
    }
  }
  std::sort(ranked.begin(), ranked.end(),
            [](const LoopOutcome* a, const LoopOutcome* b) { return a->distance < b->distance; });
  std::size_t tp = 0;
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    tp += ranked[i]->correct && ranked[i]->has_revisit;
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

LoopClosure::LoopClosure(MethodPtr method, LoopClosureConfig config, std::optional<Database> map,
                         MethodPtr yaw_method)
    : method_(std::move(method)), yaw_method_(std::move(yaw_method)), config_(config), db_(std::move(map)) {
  if (!method_) throw Error("loop closure: no method", Error::Kind::Internal);
  traits_ = method_->retrieval();
  if (!db_) return;
  for (std::size_t i = 0; i < db_->size(); ++i) {
    const Entry e = db_->entry(i);
    index_of_[e.frame] = i;
    time_.push_back(e.time);
    has_pose_.push_back(e.pose.has_value());
    pose_.push_back(e.pose.value_or(Eigen::Matrix4d::Identity()));
    xz_.push_back(e.pose ? Eigen::Vector2d((*e.pose)(0, 3), (*e.pose)(2, 3)) : Eigen::Vector2d::Zero());
    // A loaded map's odometry: its entries' poses, as LiDAR poses.
    has_odometry_.push_back(e.pose.has_value());
    odometry_.push_back(e.pose ? Eigen::Matrix4d(*e.pose * config_.lidar_to_pose) : Eigen::Matrix4d::Identity());
    path_.push_back(path_after(e.pose ? std::optional<Eigen::Matrix4d>(odometry_.back()) : std::nullopt));
    if (!traits_.key_is_final) {
      auto u = unpack_entry(db_->payload(i), db_->key(i), db_->dim());
      if (!u.descriptor) throw Error("loop closure: the map's entry " + std::to_string(i) + " has no descriptor for re-ranking");
      stored_.push_back(std::move(*u.descriptor));
    }
  }
  initial_size_ = db_->size();
}

double LoopClosure::path_after(const std::optional<Eigen::Matrix4d>& odometry) const {
  // The entry before, odometry_ and path_ of the current last one (this one not pushed yet).
  const std::size_t n = path_.size();
  if (n == 0) return 0.0;
  if (!odometry || !has_odometry_[n - 1]) return path_[n - 1];
  return path_[n - 1] + (odometry->topRightCorner<3, 1>() - odometry_[n - 1].topRightCorner<3, 1>()).norm();
}

Eigen::Matrix4d LoopClosure::carried(const RecentLoop& a, std::size_t match, const Eigen::Matrix4d& odometry) const {
  // Along the map from `match` to a's match, a's loop, along the query's stretch from a's query.
  return odometry_[match].inverse() * odometry_[a.match] * a.pose * odometry_[a.query].inverse() * odometry;
}

bool LoopClosure::consistent_loop(std::size_t match, const Eigen::Matrix4d& pose, double time,
                                  const Eigen::Matrix4d& odometry, double path) const {
  if (config_.consistency_seconds <= 0.0 || !has_odometry_[match]) return true;
  const bool b_in_map = match < initial_size_;
  int agree = 0, disagree = 0;
  for (const RecentLoop& a : recent_loops_) {
    if (time - a.time > config_.consistency_seconds || (a.match < initial_size_) != b_in_map) continue;
    if (!has_odometry_[a.match]) continue;  // (a's query has odometry: loops are kept only with it)
    const Eigen::Matrix4d e = carried(a, match, odometry).inverse() * pose;
    const double cos_angle = std::clamp((e.topLeftCorner<3, 3>().trace() - 1.0) / 2.0, -1.0, 1.0);
    const double length = std::abs(path_[match] - path_[a.match]) + std::abs(path - path_[a.query]);
    const bool ok = e.topRightCorner<3, 1>().norm() <= config_.consistency_m + config_.consistency_drift * length &&
                    std::acos(cos_angle) * 180.0 / M_PI <= config_.consistency_deg;
    ++(ok ? agree : disagree);
  }
  return disagree < agree + config_.consistency_margin;
}

FrameGeometry LoopClosure::prepare(const PointCloud& cloud) const {
  FrameGeometry g;
  g.scan = prepare_scan(cloud, config_.registration);
  if (config_.verify) g.prepared = prepare_registration(g.scan, config_.registration);
  if (yaw_method_) g.yaw = yaw_method_->describe(cloud);
  return g;
}

bool LoopClosure::aux_gives_yaw(const Descriptor& d) {
  if (!aux_gives_yaw_) aux_gives_yaw_ = method_->relative_yaw(d, d).has_value();
  return *aux_gives_yaw_;
}

std::optional<FrameGeometry> LoopClosure::stored_geometry(std::size_t index) const {
  return unpack_entry(db_->payload(index), db_->key(index), db_->dim()).geometry;
}

PreparedScan LoopClosure::prepared_entry(std::size_t index) {
  if (const auto it = cache_.find(index); it != cache_.end()) {
    cache_order_.splice(cache_order_.end(), cache_order_, it->second.second);
    return it->second.first;
  }
  PreparedScan p;
  if (const auto it = pending_.find(index); it != pending_.end()) {
    const std::shared_future<PreparedScan> made = it->second.scan;
    pending_.erase(it);
    p = made.get();  // waits where it is still being made; rethrows its failure
  } else {
    const auto g = stored_geometry(index);
    if (!g) return {};
    p = prepare_registration(g->scan, config_.registration);
  }
  keep_prepared(index, p);
  return p;
}

void LoopClosure::keep_prepared(std::size_t index, PreparedScan p) {
  if (config_.prepared_cache == 0 || cache_.count(index)) return;
  if (cache_.size() >= config_.prepared_cache) {
    cache_.erase(cache_order_.front());
    cache_order_.pop_front();
  }
  cache_order_.push_back(index);
  cache_.emplace(index, std::make_pair(std::move(p), std::prev(cache_order_.end())));
}

void LoopClosure::collect_pending(double time) {
  for (auto it = pending_.begin(); it != pending_.end();) {
    const bool ready = it->second.scan.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
    if (it->second.time > time || !ready) {
      ++it;
      continue;
    }
    try {
      keep_prepared(it->first, it->second.scan.get());
    } catch (...) {
      // Made again (and its failure thrown) where a frame verifies against it.
    }
    it = pending_.erase(it);
  }
}

double LoopClosure::stored_similarity(const Descriptor& d, FrameId f) const {
  return method_->similarity(d, stored_.at(index_of_.at(f)));
}

std::vector<Ranked> LoopClosure::rank(const Descriptor& d, double time) const {
  auto sim = [&](FrameId f) { return stored_similarity(d, f); };
  const auto keys = method_->query_keys(d);
  for (const auto& k : keys)
    if (k.size() != db_->dim())
      throw Error("loop closure: method " + method_->name() + " gives a query key of " + std::to_string(k.size()) +
                  " values for a map of " + std::to_string(db_->dim()) + "-d keys");
  const std::size_t k = config_.verify ? std::size_t(std::max(1, config_.verify_candidates)) : 1;
  return retrieve(*db_, keys, k, traits_, sim, time, config_.exclude_seconds);
}

bool LoopClosure::joined_after_window(std::size_t from, double time) const {
  const double tlim = time - config_.exclude_seconds;
  for (std::size_t i = from; i < db_->size(); ++i)
    if (!(db_->time(i) > tlim)) return false;
  return true;
}

void LoopClosure::look_ahead(const Descriptor& d, FrameId id, double time, const Executor& run_elsewhere) {
  if (!config_.verify || !db_ || db_->size() == 0 || d.key.size() != db_->dim() || !run_elsewhere) return;
  Ahead a{id, time, db_->size(), rank(d, time)};
  std::vector<std::size_t> wanted;
  for (const Ranked& r : a.ranked)
    if (-r.score <= config_.threshold) wanted.push_back(r.index);
  // A revisit being tracked goes on to the last match's next neighbours.
  if (track_match_ && config_.track_frames > 0)
    for (std::ptrdiff_t step = 1; step <= 3; ++step) {
      const std::ptrdiff_t j = std::ptrdiff_t(*track_match_) + step * track_direction_;
      if (j >= 0 && std::size_t(j) < db_->size()) wanted.push_back(std::size_t(j));
    }
  for (const std::size_t index : wanted) {
    if (cache_.count(index) || pending_.count(index)) continue;
    auto g = stored_geometry(index);
    if (!g) continue;
    auto task = std::make_shared<std::packaged_task<PreparedScan()>>(
        [scan = std::move(g->scan), c = config_.registration] { return prepare_registration(scan, c); });
    pending_[index] = {task->get_future().share(), time};
    run_elsewhere([task] { (*task)(); });
  }
  ahead_.push_back(std::move(a));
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
                                              const std::optional<Eigen::Matrix4d>& camera_pose,
                                              std::optional<FrameGeometry> geometry,
                                              const std::optional<Eigen::Matrix4d>& odometry) {
  if (d.key.empty()) throw Error("loop closure: method " + method_->name() + " gives no retrieval key");
  if (!db_) db_.emplace(d.key.size());
  if (d.key.size() != db_->dim()) {
    throw Error("loop closure: the map holds " + std::to_string(db_->dim()) + "-d keys, method " + method_->name() +
                " gives " + std::to_string(d.key.size()) + "-d (a map of another method?)");
  }
  // The ranking made ahead for this frame where no frame that joined the map since is a
  // candidate of it (look_ahead), else made now.
  std::vector<Ranked> ranked;
  bool ranked_ahead = false;
  for (Ahead& a : ahead_)
    if (a.id == id && a.time == time && joined_after_window(a.map_size, time)) {
      ranked = std::move(a.ranked);
      ranked_ahead = true;
    }
  ahead_.erase(std::remove_if(ahead_.begin(), ahead_.end(), [&](const Ahead& a) { return a.id == id || a.time <= time; }),
               ahead_.end());
  if (!ranked_ahead) ranked = rank(d, time);
  const double path = path_after(odometry);  // this frame's distance along the odometry
  std::optional<LoopMatch> out;
  auto match_of = [&](const Ranked& r) {
    LoopMatch m;
    m.query = id;
    m.match = r.frame;
    m.match_index = r.index;
    m.match_time = db_->time(r.index);
    m.distance = -r.score;
    m.reported = m.distance <= config_.threshold;
    if (m.match_index < stored_.size()) m.yaw = method_->relative_yaw(d, stored_[m.match_index]);
    return m;
  };
  if (!ranked.empty()) out = match_of(ranked[0]);
  // A method with its own yaw whose descriptors the map does not keep (DSC: its key is final)
  // keeps the descriptor's yaw part (aux: DSC's yaw signature) with the frame's geometry, so a
  // later frame's registration starts from the descriptor's yaw (reverse revisits need it).
  if (geometry && traits_.key_is_final && !yaw_method_ && geometry->yaw.empty() && geometry->yaw.aux.empty() &&
      !d.aux.empty() && aux_gives_yaw(d))
    geometry->yaw.aux = d.aux;
  if (config_.verify && out) {
    out->reported = false;
    PreparedScan query_scan;  // made at the first candidate, for all of them
    std::optional<LoopMatch> first;  // the best-ranked verified candidate
    int count = 0;
    double frame_cpu = 0.0;
    std::vector<LoopMatch::Tried> tried;
    // Loop tracking: the last loop's match and its neighbours first, then the descriptor's.
    std::vector<std::pair<Ranked, bool>> candidates;
    if (track_match_ && config_.track_frames > 0) {
      const double tlim = time - config_.exclude_seconds;
      for (const std::ptrdiff_t step : {std::ptrdiff_t(track_direction_), std::ptrdiff_t(0), -std::ptrdiff_t(track_direction_)}) {
        const std::ptrdiff_t j = std::ptrdiff_t(*track_match_) + step;
        if (j < 0 || std::size_t(j) >= db_->size() || db_->time(std::size_t(j)) > tlim) continue;
        Ranked t;
        t.index = std::size_t(j);
        t.frame = db_->frame(t.index);
        t.score = traits_.key_is_final ? -l2(d.key.data(), db_->key(t.index), db_->dim()) : stored_similarity(d, t.frame);
        candidates.emplace_back(t, true);
      }
    }
    for (const Ranked& r : ranked)
      if (std::none_of(candidates.begin(), candidates.end(), [&](const auto& c) { return c.first.index == r.index; }))
        candidates.emplace_back(r, false);
    // The candidates are verified in order, the first accepted one is the loop. With
    // verify_threads > 1 the next candidates are verified beside it on other threads, in batches
    // of that many: the same loop and registrations, found sooner; a batch's candidates after
    // the accepted one were run ahead for nothing (counted in speculative_registrations()).
    struct Job {
      LoopMatch m;
      std::optional<Eigen::Matrix4d> predicted;  // a tracked candidate's pose as the last loop predicts it
      bool from_prediction = false;              // its registration is the one from `predicted`
      Descriptor match_yaw;  // the match's stored yaw part (its descriptor's yaw, below)
      PreparedScan match_scan;
      double cpu = 0.0;  // CPU seconds of this candidate: its match's preparation and verification
    };
    Descriptor first_yaw;  // match_yaw of `first`
    const std::size_t batch = std::size_t(std::max(1, config_.verify_threads));
    std::size_t next = 0;
    bool done = false;
    // The next candidate to verify, nullopt at the end.
    auto next_job = [&]() -> std::optional<Job> {
      while (next < candidates.size()) {
        const auto& [r, tracked] = candidates[next++];
        LoopMatch m = match_of(r);
        if (!geometry) break;
        if (tracked) m.reported = true;  // not the descriptor's: no gate
        if (!m.reported) break;          // ranked by distance: the rest are farther
        auto g = stored_geometry(r.index);
        if (!g) continue;
        Job j;
        j.m = std::move(m);
        j.match_yaw = std::move(g->yaw);
        if (tracked && config_.track_prediction && odometry && last_loop_ && has_odometry_[r.index] &&
            has_odometry_[last_loop_->match])
          j.predicted = carried(*last_loop_, r.index, *odometry);
        return j;
      }
      next = candidates.size();
      return std::nullopt;
    };
    while (!done) {
      std::vector<Job> jobs;
      const auto t0 = std::chrono::steady_clock::now();
      while (jobs.size() < batch) {
        auto j = next_job();
        if (!j) break;
        const double c0 = thread_cpu_seconds();
        if (query_scan.empty())
          query_scan = geometry->prepared.empty() ? prepare_registration(geometry->scan, config_.registration)
                                                  : geometry->prepared;
        j->match_scan = prepared_entry(j->m.match_index);
        j->cpu = thread_cpu_seconds() - c0;
        jobs.push_back(std::move(*j));
      }
      if (jobs.empty()) break;
      auto run = [&](Job& j) {
        const double c0 = thread_cpu_seconds();
        if (j.predicted) {
          RegistrationResult r = register_scans(query_scan, j.match_scan, *j.predicted, config_.registration);
          r.hypotheses = 1;
          if (r.accepted) {
            j.m.registration = std::move(r);
            j.from_prediction = true;
          }
        }
        if (!j.from_prediction) j.m.registration = verify_scans(query_scan, j.match_scan, config_.registration);
        j.cpu += thread_cpu_seconds() - c0;
      };
      std::vector<std::thread> ahead;
      for (std::size_t b = 1; b < jobs.size(); ++b) ahead.emplace_back(run, std::ref(jobs[b]));
      run(jobs[0]);
      for (auto& t : ahead) t.join();
      registration_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (Job& j : jobs) {
        registration_cpu_seconds_ += j.cpu;
        if (done) {
          ++speculative_registrations_;
          continue;
        }
        ++registrations_;
        ++count;
        frame_cpu += j.cpu;
        LoopMatch& m = j.m;
        m.reported = m.registration->accepted;
        bool consistent = true;
        if (m.reported && odometry && !consistent_loop(m.match_index, m.registration->pose, time, *odometry, path)) {
          consistent = m.reported = false;
          ++inconsistent_;
        }
        tried.push_back({m.match, m.match_index, m.distance, *m.registration, consistent, j.from_prediction});
        if (m.reported || !first) {
          first = m;
          first_yaw = std::move(j.match_yaw);
        }
        done = m.reported;
      }
    }
    if (first) {
      // The descriptor's yaw of the loop (or of the best-ranked candidate), where the method
      // gives one: the match's yaw in the query's frame, as relative_yaw(query, match) gives it.
      // Only for this one: the verification does not start from it.
      if (!first->yaw && (!first_yaw.empty() || !first_yaw.aux.empty()) &&
          (!geometry->yaw.empty() || !geometry->yaw.aux.empty()))
        if (const auto y = (yaw_method_ ? *yaw_method_ : *method_).relative_yaw(geometry->yaw, first_yaw)) first->yaw = *y;
      out = first;
    }
    out->registrations = count;
    out->verify_cpu_seconds = frame_cpu;
    out->tried = std::move(tried);
    if (out->reported) {
      if (track_match_ && out->match_index != *track_match_)
        track_direction_ = out->match_index > *track_match_ ? 1 : -1;
      track_match_ = out->match_index;
      track_age_ = 0;
    } else if (track_match_ && ++track_age_ >= config_.track_frames) {
      track_match_.reset();
    }
  }
  if (camera_pose) outcomes_.push_back(outcome(id, time, *camera_pose, out));
  // Join the map.
  const std::size_t idx = db_->add(d.key, id, time, camera_pose,
                                   pack_entry(traits_.key_is_final ? nullptr : &d, geometry ? &*geometry : nullptr));
  index_of_[id] = idx;
  time_.push_back(time);
  has_pose_.push_back(camera_pose.has_value());
  pose_.push_back(camera_pose.value_or(Eigen::Matrix4d::Identity()));
  xz_.push_back(camera_pose ? Eigen::Vector2d((*camera_pose)(0, 3), (*camera_pose)(2, 3)) : Eigen::Vector2d::Zero());
  has_odometry_.push_back(odometry.has_value());
  odometry_.push_back(odometry.value_or(Eigen::Matrix4d::Identity()));
  path_.push_back(path);
  if (!traits_.key_is_final) stored_.push_back(std::move(d));
  // This frame's loop (with odometry) for the next frames: the prediction from the last loop
  // and the consistency check against the recent ones.
  const bool loop = config_.verify && out && out->reported;
  std::optional<RecentLoop> kept;
  if (loop && odometry) kept = RecentLoop{idx, out->match_index, out->registration->pose, time};
  if (loop) last_loop_ = kept;
  collect_pending(time);
  if (config_.consistency_seconds > 0.0) {
    recent_loops_.erase(std::remove_if(recent_loops_.begin(), recent_loops_.end(),
                                       [&](const RecentLoop& a) { return time - a.time > config_.consistency_seconds; }),
                        recent_loops_.end());
    if (kept) recent_loops_.push_back(*kept);
  }
  return out;
}

LoopPoseError loop_pose_error(const Eigen::Matrix4d& truth, const Eigen::Matrix4d& estimate) {
  const Eigen::Matrix4d E = truth.inverse() * estimate;
  LoopPoseError e;
  e.planar_m = E.topRightCorner<2, 1>().norm();
  e.translation_m = E.topRightCorner<3, 1>().norm();
  e.yaw_deg = std::abs(std::atan2(E(1, 0), E(0, 0))) * 180.0 / M_PI;
  return e;
}

Eigen::Matrix4d true_loop_pose(const Eigen::Matrix4d& match_pose, const Eigen::Matrix4d& query_pose,
                               const Eigen::Matrix4d& lidar_to_pose) {
  // Tr^-1 P_m^-1 P_q Tr: the LiDAR poses Tr^-1 P Tr, relative.
  return lidar_to_pose.inverse() * match_pose.inverse() * query_pose * lidar_to_pose;
}

LoopOutcome LoopClosure::outcome(FrameId id, double time, const Eigen::Matrix4d& camera_pose,
                                 const std::optional<LoopMatch>& out) const {
  const Eigen::Vector2d xz(camera_pose(0, 3), camera_pose(2, 3));
  LoopOutcome o;
  o.frame = id;
  const double tlim = time - config_.exclude_seconds;
  for (std::size_t j = 0; j < xz_.size(); ++j)
    if (has_pose_[j] && time_[j] <= tlim) o.nearest_m = std::min(o.nearest_m, (xz_[j] - xz).norm());
  o.has_revisit = o.nearest_m < config_.positive_distance_m;
  if (!out || (config_.verify && !out->reported)) return o;
  o.distance = out->distance;
  const std::size_t j = out->match_index;
  if (!has_pose_[j]) return o;
  o.match_m = (xz_[j] - xz).norm();
  if (!config_.verify) {
    o.correct = o.match_m < config_.positive_distance_m;
    return o;
  }
  const LoopPoseError e =
      loop_pose_error(true_loop_pose(pose_[j], camera_pose, config_.lidar_to_pose), out->registration->pose);
  o.error_m = e.planar_m;
  o.error_deg = e.yaw_deg;
  o.error_3d_m = e.translation_m;
  o.correct = e.planar_m <= config_.pose_tolerance_m && e.yaw_deg <= config_.pose_tolerance_deg;
  return o;
}

}  // namespace dsc
