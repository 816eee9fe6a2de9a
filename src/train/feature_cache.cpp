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
  r.need(sizeof kMagic);
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw file_error(path.string(), "not a dsc feature cache file (bad magic)");
  for (std::size_t i = 0; i < sizeof kMagic; ++i) r.get<char>();
  const auto version = r.get<std::uint32_t>();
  if (version != kVersion)
    throw file_error(path.string(), "feature cache version " + std::to_string(version) +
                                        ", expected " + std::to_string(kVersion));
  const std::string key = r.get_string();
  if (!expected_key.empty() && key != expected_key)
    throw file_error(path.string(), "feature cache key mismatch: file has '" + key + "', expected '" +
                                        expected_key + "'");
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

SequenceFeatures cached_features(const FrameSource& source, const std::string& source_id,
                                 const FeatureConfig& config, const fs::path& cache_dir, int threads,
                                 const ProgressFn& progress, const std::vector<std::uint32_t>& only) {
  const std::size_t n = source.size();
  std::string key = feature_cache_key(source_id, config, n);
  std::vector<std::size_t> todo;
  if (only.empty()) {
    for (std::size_t i = 0; i < n; ++i) todo.push_back(i);
  } else {
    std::string list;
    for (std::size_t k = 0; k < only.size(); ++k) {
      if (only[k] >= n || (k > 0 && only[k] <= only[k - 1]))
        throw Error(source.name() + ": frame subset must ascend and lie below " + std::to_string(n));
      todo.push_back(only[k]);
      list += std::to_string(only[k]) + ",";
    }
    key += ";only=" + std::to_string(only.size()) + ":" + hex16(id_hash(list));
  }
  fs::path path;
  if (!cache_dir.empty()) {
    path = feature_cache_path(cache_dir, source_id, key);
    if (fs::exists(path)) {
      SequenceFeatures seq = load_features(path, key);
      report(progress, n, n, "cached");
      return seq;
    }
  }
  const Trajectory& traj = source.trajectory();
  if (traj.size() != n)
    throw Error(source.name() + ": training needs ground-truth poses for every frame (" +
                std::to_string(traj.size()) + " poses, " + std::to_string(n) + " frames)");
  SequenceFeatures seq;
  seq.name = source.name();
  seq.frames.resize(n);
  seq.positions.resize(n);
  seq.times.resize(n);
  const auto& sc = config.segmentation;
  for (std::size_t i = 0; i < n; ++i) {
    seq.positions[i] = traj.ground_xz(i);
    seq.times[i] = traj.has_times() ? traj.times[i] : 0.1 * static_cast<double>(i);
    if (only.empty()) continue;
    // Stays empty (mask 0) unless in the subset.
    seq.frames[i] = SegmentFeatures::empty(sc.num_sectors, sc.num_rings);
  }
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mutex;
  std::string failure;
  auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      const std::size_t i = todo[k];
      try {
        seq.frames[i] = compute_segment_features(source.frame(i), config);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty()) failure = source.name() + " frame " + std::to_string(i) + ": " + e.what();
        next = todo.size();
        return;
      }
      const std::size_t d = ++done;
      std::lock_guard<std::mutex> lock(mutex);
      report(progress, d, todo.size(), seq.name);
    }
  };
  const int t = std::max(1, threads);
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (!failure.empty()) throw Error(failure);
  if (!path.empty()) save_features(path, seq, key);
  return seq;
}

}  // namespace dsc::train
