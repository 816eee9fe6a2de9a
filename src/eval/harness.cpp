#include "dsc/byte_order.hpp"
#include "dsc/eval/harness.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"

namespace dsc::eval {

namespace {

// "DSCC": a descriptor cache entry (docs/io.md). Entries written before it had its own magic
// carry "DSCD" with the same layout and are still read; `dsc describe`'s files (also "DSCD",
// another layout) never sit in a cache folder.
constexpr char kMagic[4] = {'D', 'S', 'C', 'C'};
constexpr char kLegacyMagic[4] = {'D', 'S', 'C', 'D'};
constexpr std::uint32_t kVersion = 1;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string fingerprint(const std::string& text) { return hex16(fnv1a(text)); }

std::string file_fingerprint(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return hex16(fnv1a(bytes));
}

void write_descriptor(const std::filesystem::path& path, const Descriptor& d) {
  std::string out(kMagic, 4);
  dsc::append_bytes(out, kVersion);
  dsc::append_bytes(out, d.rows);
  dsc::append_bytes(out, d.cols);
  const std::uint64_t nv = d.values.size(), nk = d.key.size(), na = d.aux.size();
  dsc::append_bytes(out, nv);
  dsc::append_bytes(out, nk);
  dsc::append_bytes(out, na);
  for (const auto* v : {&d.values, &d.key, &d.aux})
    out.append(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(float));
  const std::uint64_t check = fnv1a(out);
  dsc::append_bytes(out, check);
  write_file_atomic(path, out);
}

std::optional<Descriptor> read_descriptor(const std::filesystem::path& path) {
  // Missing or unreadable (a directory, a FIFO): not cached.
  std::string bytes;
  try {
    bytes = read_file(path);
  } catch (const Error&) {
    return std::nullopt;
  }
  constexpr std::size_t header = 4 + 3 * 4 + 3 * 8;
  if (bytes.size() < header + 8 ||
      (std::memcmp(bytes.data(), kMagic, 4) != 0 && std::memcmp(bytes.data(), kLegacyMagic, 4) != 0))
    return std::nullopt;
  std::uint32_t version = 0;
  Descriptor d;
  std::uint64_t nv = 0, nk = 0, na = 0;
  const char* p = bytes.data() + 4;
  std::memcpy(&version, p, 4);
  std::memcpy(&d.rows, p + 4, 4);
  std::memcpy(&d.cols, p + 8, 4);
  std::memcpy(&nv, p + 12, 8);
  std::memcpy(&nk, p + 20, 8);
  std::memcpy(&na, p + 28, 8);
  if (version != kVersion) return std::nullopt;
  const std::uint64_t cap = (bytes.size() - header - 8) / sizeof(float);
  if (nv > cap || nk > cap || na > cap) return std::nullopt;  // (checked one by one: their sum may wrap)
  const std::uint64_t total = nv + nk + na;
  if (total > cap || header + total * sizeof(float) + 8 != bytes.size()) return std::nullopt;
  std::uint64_t check = 0;
  std::memcpy(&check, bytes.data() + bytes.size() - 8, 8);
  if (check != fnv1a(std::string_view(bytes).substr(0, bytes.size() - 8))) return std::nullopt;
  const char* f = bytes.data() + header;
  for (auto [v, n] : {std::pair{&d.values, nv}, std::pair{&d.key, nk}, std::pair{&d.aux, na}}) {
    v->resize(n);
    if (n > 0) std::memcpy(v->data(), f, n * sizeof(float));
    f += n * sizeof(float);
    for (float x : *v)
      if (!std::isfinite(x)) return std::nullopt;  // a broken entry is described again
  }
  return d;
}

std::filesystem::path DescriptorCache::path(const MethodEntry& m, const std::string& source_id,
                                            const PerturbConfig& perturbation, std::size_t frame) const {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.desc", frame);
  return root_ / (m.name + "-" + m.fingerprint) / source_id / perturbation.tag() / name;
}

std::optional<Descriptor> DescriptorCache::load(const MethodEntry& m, const std::string& source_id,
                                                const PerturbConfig& perturbation, std::size_t frame) const {
  return read_descriptor(path(m, source_id, perturbation, frame));
}

void DescriptorCache::store(const MethodEntry& m, const std::string& source_id, const PerturbConfig& perturbation,
                            std::size_t frame, const Descriptor& d) const {
  const auto p = path(m, source_id, perturbation, frame);
  std::error_code ec;
  std::filesystem::create_directories(p.parent_path(), ec);
  if (ec) throw file_error(p.parent_path().string(), "cannot create cache folder: " + ec.message());
  write_descriptor(p, d);
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  const std::size_t workers = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(1, threads)));
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (;;) {
      if (failed.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < workers; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

std::vector<PastFrame> perturb_past(const std::vector<PastFrame>& past, const PerturbConfig& perturbation,
                                    std::size_t frame) {
  if (!perturbation.active()) return past;
  const double yaw = perturbation_yaw(perturbation, frame);
  Eigen::Matrix4d r = Eigen::Matrix4d::Identity();
  r(0, 0) = std::cos(yaw), r(0, 1) = -std::sin(yaw), r(1, 0) = std::sin(yaw), r(1, 1) = std::cos(yaw);
  std::vector<PastFrame> out;
  for (const auto& p : past) out.push_back({perturb(p.cloud, perturbation, frame), r * p.pose * r.transpose()});
  return out;
}

namespace {

// The one describing loop: result[p][m][frame] when keep, else only the cache is filled.
std::vector<std::vector<std::vector<Descriptor>>> describe_multi(
    const FrameSource& source, std::string source_id, const std::vector<MethodEntry>& methods,
    const std::vector<std::uint32_t>& frames, const std::vector<PerturbConfig>& perturbations,
    const DescribeOptions& options, const ProgressFn& progress, std::vector<DescribeStats>* stats, bool keep) {
  if (source_id.empty()) source_id = source.name();
  for (auto f : frames)
    if (f >= source.size())
      throw Error("frame " + std::to_string(f) + " is out of range of source '" + source.name() + "' (" +
                  std::to_string(source.size()) + " frames)");
  const std::optional<DescriptorCache> cache =
      options.cache_dir.empty() ? std::nullopt : std::optional<DescriptorCache>(DescriptorCache(options.cache_dir));
  if (!keep && !cache) throw Error("prefetch_descriptors needs a cache folder", Error::Kind::Internal);
  const std::size_t np = perturbations.size(), nm = methods.size();
  std::vector<std::vector<std::vector<Descriptor>>> result(
      keep ? np : 0, std::vector<std::vector<Descriptor>>(nm, std::vector<Descriptor>(source.size())));
  std::vector<DescribeStats> st(np);
  for (auto& x : st) {
    x.frames = frames.size();
    x.methods.resize(nm);
  }
  std::mutex mutex;  // guards st and progress
  std::size_t done = 0;
  const auto start = std::chrono::steady_clock::now();

  parallel_for(frames.size(), options.threads, [&](std::size_t k) {
    const std::uint32_t f = frames[k];
    // missing[p][m]: not in the cache (or no cache).
    std::vector<std::vector<bool>> missing(np, std::vector<bool>(nm, true));
    std::vector<bool> any_missing(np, false);
    bool load = false;
    for (std::size_t p = 0; p < np; ++p) {
      for (std::size_t m = 0; m < nm; ++m) {
        if (cache) {
          if (keep) {
            if (auto d = cache->load(methods[m], source_id, perturbations[p], f)) {
              result[p][m][f] = std::move(*d);
              missing[p][m] = false;
            }
          } else if (std::filesystem::exists(cache->path(methods[m], source_id, perturbations[p], f))) {
            missing[p][m] = !read_descriptor(cache->path(methods[m], source_id, perturbations[p], f));
          }
        }
        any_missing[p] = any_missing[p] || missing[p][m];
      }
      load = load || any_missing[p];
    }
    double load_s = 0;
    std::vector<std::vector<double>> describe_s(np, std::vector<double>(nm, 0.0));
    if (load) {
      const auto t0 = std::chrono::steady_clock::now();
      const PointCloud raw = source.frame(f);
      int history = 0;  // previous frames some method still to describe reads
      for (std::size_t m = 0; m < nm; ++m)
        for (std::size_t p = 0; p < np; ++p)
          if (missing[p][m]) history = std::max(history, methods[m].method->past_frames());
      const std::vector<PastFrame> past_raw = past_frames(source, f, history);
      load_s = seconds_since(t0);
      for (std::size_t p = 0; p < np; ++p) {
        if (!any_missing[p]) continue;
        const PointCloud cloud = perturbations[p].active() ? perturb(raw, perturbations[p], f) : raw;
        const std::vector<PastFrame> past = perturb_past(past_raw, perturbations[p], f);
        for (std::size_t m = 0; m < nm; ++m) {
          if (!missing[p][m]) continue;
          const auto t1 = std::chrono::steady_clock::now();
          const Method& method = *methods[m].method;
          Descriptor d = method.past_frames() > 0 ? method.describe_with_past(cloud, past) : method.describe(cloud);
          describe_s[p][m] = seconds_since(t1);
          if (cache) cache->store(methods[m], source_id, perturbations[p], f, d);
          if (keep) result[p][m][f] = std::move(d);
        }
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    for (std::size_t p = 0; p < np; ++p) {
      if (any_missing[p]) {
        ++st[p].loaded;
        st[p].load_seconds += load_s;
      }
      for (std::size_t m = 0; m < nm; ++m) {
        if (missing[p][m]) {
          ++st[p].methods[m].computed;
          st[p].methods[m].describe_seconds += describe_s[p][m];
        } else {
          ++st[p].methods[m].cached;
        }
      }
    }
    ++done;
    if (progress) {
      const double el = seconds_since(start);
      char status[64];
      std::snprintf(status, sizeof status, "%.1f frames/s", el > 0 ? static_cast<double>(done) / el : 0.0);
      progress(done, frames.size(), status);
    }
  });
  if (stats) *stats = st;
  return result;
}

}  // namespace

std::vector<std::vector<Descriptor>> describe_frames(const FrameSource& source, std::string source_id,
                                                     const std::vector<MethodEntry>& methods,
                                                     const std::vector<std::uint32_t>& frames,
                                                     const DescribeOptions& options, const ProgressFn& progress,
                                                     DescribeStats* stats) {
  std::vector<DescribeStats> st;
  auto r = describe_multi(source, std::move(source_id), methods, frames, {options.perturbation}, options, progress,
                          &st, true);
  if (stats) *stats = st[0];
  return std::move(r[0]);
}

void prefetch_descriptors(const FrameSource& source, std::string source_id, const std::vector<MethodEntry>& methods,
                          const std::vector<std::uint32_t>& frames, const std::vector<PerturbConfig>& perturbations,
                          const DescribeOptions& options, const ProgressFn& progress,
                          std::vector<DescribeStats>* stats) {
  describe_multi(source, std::move(source_id), methods, frames, perturbations, options, progress, stats, false);
}

std::vector<double> score_pairs(const Method& method, const std::vector<Descriptor>& query_desc,
                                const std::vector<Descriptor>& database_desc, const std::vector<Pair>& pairs,
                                int threads, const ProgressFn& progress) {
  std::vector<double> scores(pairs.size());
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (pairs.size() + kChunk - 1) / kChunk;
  std::size_t done = 0;
  std::mutex mutex;
  parallel_for(chunks, threads, [&](std::size_t c) {
    const std::size_t end = std::min(pairs.size(), (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) {
      const Pair& p = pairs[i];
      if (p.query >= query_desc.size() || p.database >= database_desc.size() || query_desc[p.query].empty() ||
          database_desc[p.database].empty())
        throw Error("score_pairs: no descriptor of frame " + std::to_string(p.query) + " or " +
                        std::to_string(p.database),
                    Error::Kind::Internal);
      const double s = method.similarity(query_desc[p.query], database_desc[p.database]);
      scores[i] = std::isnan(s) ? -std::numeric_limits<double>::infinity() : s;
    }
    std::lock_guard<std::mutex> lock(mutex);
    done += end - c * kChunk;
    if (progress) progress(done, pairs.size(), "pairs");
  });
  return scores;
}

}  // namespace dsc::eval
