// The on-disk cache of per-frame segment features (one file per sequence).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/train.hpp"
#include "frame_loop.hpp"

namespace dsc::train {

namespace {

constexpr char kMagic[8] = {'D', 'S', 'C', 'F', 'E', 'A', 'T', '1'};
// 2: each valid segment also stores max_z (version 1 files are not read: their key names
// format=1, so a version-2 build renders the sequence again).
constexpr std::uint32_t kVersion = 2;

std::uint64_t id_hash(const std::string& s) { return fnv1a(s, kFnv1aBasisFileV1); }

class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(T));
  }
  void put_string(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    bytes_.append(s);
  }
  void put_raw(const char* p, std::size_t n) { bytes_.append(p, n); }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, const fs::path& path) : bytes_(bytes), path_(path) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  void need(std::size_t n) const {
    if (bytes_.size() - pos_ < n)
      throw file_error(path_.string(), "feature cache truncated at byte " + std::to_string(pos_));
  }
  bool at_end() const { return pos_ == bytes_.size(); }
  // Magic, version and key of a cache file ("feature cache", "point cache"); returns the key.
  std::string header(const char (&magic)[8], std::uint32_t expected_version, const char* what,
                     const std::string& expected_key) {
    need(sizeof magic);
    if (std::memcmp(bytes_.data(), magic, sizeof magic) != 0)
      throw file_error(path_.string(), std::string("not a dsc ") + what + " file (bad magic)");
    pos_ += sizeof magic;
    const auto version = get<std::uint32_t>();
    if (version != expected_version)
      throw file_error(path_.string(), std::string(what) + " version " + std::to_string(version) + ", expected " +
                                           std::to_string(expected_version));
    std::string key = get_string();
    if (!expected_key.empty() && key != expected_key)
      throw file_error(path_.string(), std::string(what) + " key mismatch: file has '" + key + "', expected '" +
                                           expected_key + "'");
    return key;
  }

 private:
  const std::string& bytes_;
  fs::path path_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string feature_cache_key(const std::string& source_id, const FeatureConfig& config,
                              std::size_t num_frames) {
  std::ostringstream os;
  os.precision(17);
  os << "source=" << source_id << ";Ns=" << config.segmentation.num_sectors
     << ";Nr=" << config.segmentation.num_rings << ";Lmax=" << config.segmentation.max_range
     << ";min_points=" << config.min_points << ";frames=" << num_frames << ";format=" << kVersion;
  return os.str();
}

fs::path feature_cache_path(const fs::path& cache_dir, const std::string& source_id,
                            const std::string& key) {
  std::string name;
  for (char c : source_id) name += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  if (name.size() > 48) name.resize(48);
  return cache_dir / (name + "-" + hex16(id_hash(key)) + ".dscf");
}

void save_features(const fs::path& path, const SequenceFeatures& seq, const std::string& key) {
  const std::size_t n = seq.size();
  if (seq.positions.size() != n || seq.times.size() != n)
    throw Error("save_features: " + seq.name + ": positions/times do not match the frame count",
                Error::Kind::Internal);
  Writer w;
  w.put_raw(kMagic, sizeof kMagic);
  w.put(kVersion);
  w.put_string(key);
  w.put_string(seq.name);
  const int ns = n ? seq.frames[0].num_sectors : 0, nr = n ? seq.frames[0].num_rings : 0;
  w.put(static_cast<std::int32_t>(ns));
  w.put(static_cast<std::int32_t>(nr));
  w.put(static_cast<std::uint64_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const SegmentFeatures& f = seq.frames[i];
    if (f.num_sectors != ns || f.num_rings != nr)
      throw Error("save_features: frames of different segmentations", Error::Kind::Internal);
    w.put(seq.positions[i].x());
    w.put(seq.positions[i].y());
    w.put(seq.times[i]);
    const std::uint32_t valid = static_cast<std::uint32_t>(f.num_valid());
    w.put(valid);
    for (int s = 0; s < f.num_segments(); ++s) {
      const auto u = static_cast<std::size_t>(s);
      if (!f.mask[u]) continue;
      w.put(static_cast<std::uint32_t>(s));
      for (int k = 0; k < 3; ++k) w.put(f.centroids[3 * u + static_cast<std::size_t>(k)]);
      for (int k = 0; k < 3; ++k) w.put(f.eigenvalues[3 * u + static_cast<std::size_t>(k)]);
      w.put(f.counts.empty() ? std::uint32_t{0} : f.counts[u]);
      w.put(f.max_z.empty() ? 0.f : f.max_z[u]);
    }
  }
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  write_file_atomic(path, w.bytes());
}

SequenceFeatures load_features(const fs::path& path, const std::string& expected_key) {
  const std::string bytes = read_file(path);
  Reader r(bytes, path);
  r.header(kMagic, kVersion, "feature cache", expected_key);
  SequenceFeatures seq;
  seq.name = r.get_string();
  const int ns = r.get<std::int32_t>(), nr = r.get<std::int32_t>();
  const auto n = r.get<std::uint64_t>();
  if (ns < 0 || nr < 0 || (n > 0 && (ns == 0 || nr == 0)))
    throw file_error(path.string(), "bad segmentation size in feature cache");
  const std::size_t S = static_cast<std::size_t>(ns) * static_cast<std::size_t>(nr);
  r.need(n * 28);  // the fixed part of every frame, before allocating
  seq.frames.resize(n);
  seq.positions.resize(n);
  seq.times.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = r.get<double>(), z = r.get<double>();
    seq.positions[i] = {x, z};
    seq.times[i] = r.get<double>();
    SegmentFeatures& f = seq.frames[i];
    f = SegmentFeatures::empty(ns, nr);
    const auto valid = r.get<std::uint32_t>();
    if (valid > S) throw file_error(path.string(), "frame " + std::to_string(i) + ": too many segments");
    r.need(static_cast<std::size_t>(valid) * 36);
    for (std::uint32_t v = 0; v < valid; ++v) {
      const auto s = r.get<std::uint32_t>();
      if (s >= S) throw file_error(path.string(), "frame " + std::to_string(i) + ": segment index out of range");
      for (std::size_t k = 0; k < 3; ++k) f.centroids[3 * s + k] = r.get<float>();
      for (std::size_t k = 0; k < 3; ++k) f.eigenvalues[3 * s + k] = r.get<float>();
      f.counts[s] = r.get<std::uint32_t>();
      f.max_z[s] = r.get<float>();
      f.mask[s] = 1;
    }
  }
  if (!r.at_end()) throw file_error(path.string(), "trailing bytes after the last frame");
  return seq;
}

std::string frame_subset_key(const std::vector<std::uint32_t>& only, std::size_t n, const std::string& name,
                             std::vector<std::size_t>& todo) {
  todo.clear();
  if (only.empty()) {
    for (std::size_t i = 0; i < n; ++i) todo.push_back(i);
    return {};
  }
  std::string list;
  for (std::size_t k = 0; k < only.size(); ++k) {
    if (only[k] >= n || (k > 0 && only[k] <= only[k - 1]))
      throw Error(name + ": frame subset must ascend and lie below " + std::to_string(n));
    todo.push_back(only[k]);
    list += std::to_string(only[k]) + ",";
  }
  return ";only=" + std::to_string(only.size()) + ":" + hex16(id_hash(list));
}

void frame_ground_truth(const FrameSource& source, std::vector<Eigen::Vector2d>& positions,
                        std::vector<double>& times) {
  const std::size_t n = source.size();
  const Trajectory& traj = source.trajectory();
  if (traj.size() != n)
    throw Error(source.name() + ": training needs ground-truth poses for every frame (" +
                std::to_string(traj.size()) + " poses, " + std::to_string(n) + " frames)");
  positions.resize(n);
  times.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    positions[i] = traj.ground_xz(i);
    times[i] = traj.has_times() ? traj.times[i] : 0.1 * static_cast<double>(i);
  }
}

void for_each_frame(const FrameSource& source, const std::vector<std::size_t>& todo, int threads,
                    const ProgressFn& progress, const std::string& label,
                    const std::function<void(std::size_t, const PointCloud&)>& work) {
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mutex;
  std::string failure;
  auto loop = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      const std::size_t i = todo[k];
      try {
        work(i, source.frame(i));
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty()) failure = source.name() + " frame " + std::to_string(i) + ": " + e.what();
        next = todo.size();
        return;
      }
      const std::size_t d = ++done;
      std::lock_guard<std::mutex> lock(mutex);
      report(progress, d, todo.size(), label);
    }
  };
  const int t = std::max(1, threads);
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(loop);
  loop();
  for (auto& th : pool) th.join();
  if (!failure.empty()) throw Error(failure);
}

SequenceFeatures cached_features(const FrameSource& source, const std::string& source_id,
                                 const FeatureConfig& config, const fs::path& cache_dir, int threads,
                                 const ProgressFn& progress, const std::vector<std::uint32_t>& only) {
  const std::size_t n = source.size();
  std::vector<std::size_t> todo;
  const std::string key = feature_cache_key(source_id, config, n) + frame_subset_key(only, n, source.name(), todo);
  fs::path path;
  if (!cache_dir.empty()) {
    path = feature_cache_path(cache_dir, source_id, key);
    if (fs::exists(path)) {
      SequenceFeatures seq = load_features(path, key);
      report(progress, n, n, "cached");
      return seq;
    }
  }
  SequenceFeatures seq;
  seq.name = source.name();
  seq.frames.resize(n);
  frame_ground_truth(source, seq.positions, seq.times);
  const auto& sc = config.segmentation;
  if (!only.empty())  // frames outside the subset stay empty (mask 0)
    for (std::size_t i = 0; i < n; ++i) seq.frames[i] = SegmentFeatures::empty(sc.num_sectors, sc.num_rings);
  for_each_frame(source, todo, threads, progress, seq.name,
                 [&](std::size_t i, const PointCloud& cloud) { seq.frames[i] = compute_segment_features(cloud, config); });
  if (!path.empty()) save_features(path, seq, key);
  return seq;
}


// ---------------------------------------------------------------------------------------------
// Prepared points (PointNetVLAD).

namespace {
constexpr char kPointMagic[8] = {'D', 'S', 'C', 'P', 'T', 'S', '0', '1'};
constexpr std::uint32_t kPointVersion = 1;
}  // namespace

std::string point_cache_key(const std::string& source_id, const PointNetVladInput& in, std::size_t num_frames) {
  std::ostringstream os;
  os.precision(17);
  os << "source=" << source_id << ";points=" << in.num_points << ";range=" << in.min_range << "-" << in.max_range
     << ";ground=" << in.ground_cell << "," << in.ground_clearance << ";seed=" << in.seed << ";frames=" << num_frames
     << ";format=" << kPointVersion;
  return os.str();
}

fs::path point_cache_path(const fs::path& cache_dir, const std::string& source_id, const std::string& key) {
  fs::path p = feature_cache_path(cache_dir, source_id, key);
  return p.replace_extension(".dscp");
}

void save_points(const fs::path& path, const SequencePoints& seq, const std::string& key) {
  const std::size_t n = seq.size();
  const std::size_t per = 3 * static_cast<std::size_t>(seq.num_points);
  if (seq.times.size() != n || seq.points.size() != n * per)
    throw Error("save_points: " + seq.name + ": points/times do not match the frame count", Error::Kind::Internal);
  Writer w;
  w.put_raw(kPointMagic, sizeof kPointMagic);
  w.put(kPointVersion);
  w.put_string(key);
  w.put_string(seq.name);
  w.put(static_cast<std::int32_t>(seq.num_points));
  w.put(static_cast<std::uint64_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    w.put(seq.positions[i].x());
    w.put(seq.positions[i].y());
    w.put(seq.times[i]);
    w.put_raw(reinterpret_cast<const char*>(seq.frame(i)), per * sizeof(float));
  }
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  write_file_atomic(path, w.bytes());
}

SequencePoints load_points(const fs::path& path, const std::string& expected_key) {
  const std::string bytes = read_file(path);
  Reader r(bytes, path);
  r.header(kPointMagic, kPointVersion, "point cache", expected_key);
  SequencePoints seq;
  seq.name = r.get_string();
  seq.num_points = r.get<std::int32_t>();
  const auto n = r.get<std::uint64_t>();
  if (seq.num_points < 1 || seq.num_points > (1 << 20)) throw file_error(path.string(), "bad point count in point cache");
  const std::size_t per = 3 * static_cast<std::size_t>(seq.num_points);
  r.need(n * (24 + per * sizeof(float)));  // every frame, before allocating
  seq.positions.resize(n);
  seq.times.resize(n);
  seq.points.resize(n * per);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = r.get<double>(), z = r.get<double>();
    seq.positions[i] = {x, z};
    seq.times[i] = r.get<double>();
    for (std::size_t k = 0; k < per; ++k) seq.points[i * per + k] = r.get<float>();
  }
  if (!r.at_end()) throw file_error(path.string(), "trailing bytes after the last frame");
  return seq;
}

SequencePoints cached_points(const FrameSource& source, const std::string& source_id, const PointNetVladInput& input,
                             const fs::path& cache_dir, int threads, const ProgressFn& progress,
                             const std::vector<std::uint32_t>& only) {
  input.validate();
  const std::size_t n = source.size();
  std::vector<std::size_t> todo;
  const std::string key = point_cache_key(source_id, input, n) + frame_subset_key(only, n, source.name(), todo);
  fs::path path;
  if (!cache_dir.empty()) {
    path = point_cache_path(cache_dir, source_id, key);
    if (fs::exists(path)) {
      SequencePoints seq = load_points(path, key);
      report(progress, n, n, "cached");
      return seq;
    }
  }
  SequencePoints seq;
  seq.name = source.name();
  seq.num_points = input.num_points;
  frame_ground_truth(source, seq.positions, seq.times);
  const std::size_t per = 3 * static_cast<std::size_t>(input.num_points);
  seq.points.assign(n * per, 0.f);
  for_each_frame(source, todo, threads, progress, seq.name, [&](std::size_t i, const PointCloud& cloud) {
    const std::vector<float> p = pointnetvlad_input(cloud, input);
    std::copy(p.begin(), p.end(), seq.points.begin() + static_cast<std::ptrdiff_t>(i * per));
  });
  if (!path.empty()) save_points(path, seq, key);
  return seq;
}

SequenceFeatures ground_truth_only(const SequencePoints& seq) {
  SequenceFeatures f;
  f.name = seq.name;
  f.positions = seq.positions;
  f.times = seq.times;
  f.frames.resize(seq.size());
  return f;
}

SequencePoints join_point_passes(const std::vector<SequencePoints>& passes, const std::string& name) {
  if (passes.empty()) throw Error("join_point_passes: no passes", Error::Kind::Internal);
  SequencePoints out;
  out.name = name;
  out.num_points = passes.front().num_points;
  for (const auto& p : passes) {
    if (p.num_points != out.num_points) throw Error("join_point_passes: passes of different point counts");
    out.points.insert(out.points.end(), p.points.begin(), p.points.end());
    out.positions.insert(out.positions.end(), p.positions.begin(), p.positions.end());
    out.times.insert(out.times.end(), p.times.begin(), p.times.end());
  }
  return out;
}

}  // namespace dsc::train
