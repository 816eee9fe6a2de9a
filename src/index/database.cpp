// Exact k-NN over int8-bounded keys; see include/dsc/database.hpp and docs/database.md.
#include "dsc/database.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <mutex>
#include <queue>
#include <utility>

#include "dsc/error.hpp"
#include "bounds.hpp"
#include "kernels.hpp"
#include "storage.hpp"

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace dsc {

using index_detail::Chunk;
using index_detail::Directory;
using index_detail::kBlockRows;
using index_detail::kGroupBytes;
using index_detail::kGroupDims;
using index_detail::kSlack;
using index_detail::Quantised;
using index_detail::float_up;

namespace {

thread_local QueryStats g_stats;

index_detail::Kernels pick_kernels(DatabaseConfig::Kernel k) {
  using K = DatabaseConfig::Kernel;
  const bool vnni = index_detail::cpu_has_avx512_vnni();
  const bool avx2 = index_detail::cpu_has_avx2();
  if (k == K::Avx512Vnni || (k == K::Auto && vnni)) {
    if (!vnni) throw Error("database: this CPU has no AVX-512 VNNI", Error::Kind::BadInput);
    return index_detail::avx512_vnni_kernels();
  }
  if (k == K::Avx2 || (k == K::Auto && avx2)) {
    if (!avx2) throw Error("database: this CPU has no AVX2", Error::Kind::BadInput);
    return index_detail::avx2_kernels();
  }
  return index_detail::portable_kernels();
}

struct Candidate {
  float lb;
  std::size_t index;
};

// (squared exact distance, index): ordering of the final answer.
using Scored = std::pair<double, std::size_t>;

}  // namespace

namespace index_detail {

void* alloc_big(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  if (bytes < kHuge) {
    void* p = std::malloc(std::max<std::size_t>(bytes, 1));
    if (!p) throw std::bad_alloc();
    return p;
  }
  const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
  void* p = std::aligned_alloc(kHuge, rounded);
  if (!p) throw std::bad_alloc();
#ifdef __linux__
  ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure is harmless
#endif
  return p;
}

void FreeBig::operator()(void* p) const noexcept { std::free(p); }

}  // namespace index_detail

// ---- Impl --------------------------------------------------------------------------------------

struct Database::Impl {
  std::size_t dim;
  std::size_t groups;      // ceil(dim / 4)
  std::size_t chunk_rows;  // multiple of 16
  DatabaseConfig config;
  index_detail::Kernels kernels;

  std::mutex write_mutex;
  std::vector<std::unique_ptr<Chunk>> chunks;     // writer side
  std::vector<std::unique_ptr<Directory>> dirs;   // every directory ever published
  std::atomic<const Directory*> dir{nullptr};
  std::atomic<std::size_t> count{0};
  // Index of the first entry whose time is smaller than its predecessor's (max: none): below it
  // the times are sorted and the exclusion window is a prefix found by binary search.
  std::atomic<std::size_t> first_unsorted{std::numeric_limits<std::size_t>::max()};
  double last_time = -std::numeric_limits<double>::infinity();
  MapOrigin origin;

  Impl(std::size_t d, DatabaseConfig c)
      : dim(d), groups((d + kGroupDims - 1) / kGroupDims), config(c) {
    if (d == 0) throw Error("database: key dimension must be positive", Error::Kind::BadInput);
    chunk_rows = std::max<std::size_t>(kBlockRows, (c.chunk_rows + kBlockRows - 1) / kBlockRows * kBlockRows);
    kernels = pick_kernels(c.kernel);
  }

  const Chunk& chunk_of(const Directory& d, std::size_t i) const { return *d.chunks[i / chunk_rows]; }

  std::size_t add(const float* key, FrameId frame, double time,
                  const std::optional<Eigen::Matrix4d>& pose, std::vector<float> payload) {
    for (std::size_t j = 0; j < dim; ++j) {
      if (!std::isfinite(key[j])) throw Error("database: key has a non-finite value", Error::Kind::BadInput);
    }
    if (!std::isfinite(time)) throw Error("database: timestamp is not finite", Error::Kind::BadInput);
    std::lock_guard<std::mutex> lock(write_mutex);
    const std::size_t i = count.load(std::memory_order_relaxed);
    const std::size_t c = i / chunk_rows, r = i % chunk_rows;
    if (c == chunks.size()) {
      chunks.push_back(std::make_unique<Chunk>(chunk_rows, dim, groups));
      auto next = std::make_unique<Directory>();
      if (const Directory* old = dir.load(std::memory_order_relaxed)) next->chunks = old->chunks;
      next->chunks.push_back(chunks.back().get());
      dir.store(next.get(), std::memory_order_release);
      dirs.push_back(std::move(next));
    }
    Chunk& ch = *chunks[c];
    std::copy(key, key + dim, ch.keys + r * dim);
    std::int8_t codes[4096];
    std::vector<std::int8_t> big;
    std::int8_t* cp = codes;
    if (groups * kGroupDims > sizeof codes) {
      big.resize(groups * kGroupDims);
      cp = big.data();
    }
    const Quantised qz = kernels.quantise(key, dim, cp);
    std::int8_t* blk = ch.codes + (r / kBlockRows) * groups * kGroupBytes;
    const std::size_t lane = r % kBlockRows;
    std::fill(cp + dim, cp + groups * kGroupDims, std::int8_t{0});  // padding dims
    for (std::size_t g = 0; g < groups; ++g) {  // 4 dims at a time
      std::memcpy(blk + g * kGroupBytes + lane * kGroupDims, cp + g * kGroupDims, kGroupDims);
    }
    ch.scale[r] = qz.scale;
    ch.err[r] = qz.err;
    ch.block_err[r / kBlockRows] = lane == 0 ? qz.err : std::max(ch.block_err[r / kBlockRows], qz.err);
    ch.norm2[r] = qz.norm2;
    ch.codesum[r] = 128 * qz.sum;
    ch.time[r] = time;
    ch.frame[r] = frame;
    ch.has_pose[r] = pose.has_value();
    if (pose) {
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 4; ++b) ch.pose[r * 12 + std::size_t(a * 4 + b)] = (*pose)(a, b);
      }
    }
    ch.payload[r] = std::move(payload);
    if (time < last_time && first_unsorted.load(std::memory_order_relaxed) == std::numeric_limits<std::size_t>::max()) {
      first_unsorted.store(i, std::memory_order_relaxed);
    }
    last_time = std::max(last_time, time);
    count.store(i + 1, std::memory_order_release);
    return i;
  }

  // Entries [0, end) of the published prefix [0, n) whose time may be <= tlim.
  std::size_t window_end(const Directory& d, std::size_t n, double tlim) const {
    if (tlim == std::numeric_limits<double>::infinity()) return n;
    if (first_unsorted.load(std::memory_order_relaxed) < n) return n;  // unsorted: filter per row
    std::size_t lo = 0, hi = n;  // first index with time > tlim
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (chunk_of(d, mid).time[mid % chunk_rows] <= tlim) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  std::vector<Match> finish(std::vector<Scored>& best, const Directory& d) const {
    std::sort(best.begin(), best.end());
    std::vector<Match> out;
    out.reserve(best.size());
    for (const auto& [d2, i] : best) out.push_back({chunk_of(d, i).frame[i % chunk_rows], std::sqrt(d2), i});
    return out;
  }

  std::vector<Match> query(const float* key, std::size_t k, double tlim) const {
    g_stats = {};
    const std::size_t n = count.load(std::memory_order_acquire);
    if (k == 0 || n == 0) return {};
    const Directory& d = *dir.load(std::memory_order_acquire);
    const std::size_t m = window_end(d, n, tlim);

    // The query's codes and constants.
    const std::size_t dim4 = groups * kGroupDims;
    std::vector<std::int8_t> qs(dim4, 0);
    std::vector<std::uint8_t> qu(dim4, 128);
    const Quantised qq = kernels.quantise(key, dim, qs.data());
    for (std::size_t j = 0; j < dim4; ++j) qu[j] = static_cast<std::uint8_t>(qs[j] + 128);
    const float A = qq.norm2;
    const float B = 2.0f * qq.scale;
    const float eq = qq.err;

    // Threshold: the k-th smallest upper bound seen so far (max-heap of the k smallest).
    std::priority_queue<float> ubs;
    float tau = std::numeric_limits<float>::infinity();
    std::vector<Candidate> cands;
    auto offer = [&](float lb, float ub, std::size_t i) {
      if (ub < tau) {
        ubs.push(ub);
        if (ubs.size() > k) ubs.pop();
        if (ubs.size() == k) tau = ubs.top();
      }
      if (lb <= tau) cands.push_back({lb, i});
    };

    // Rows of the last, partly written block have no readable codes (the writer may be filling
    // the block): they are measured exactly.
    const std::size_t full_blocks = n / kBlockRows;
    const std::size_t scan_blocks = std::min(full_blocks, (m + kBlockRows - 1) / kBlockRows);
    for (std::size_t i = scan_blocks * kBlockRows; i < m; ++i) {
      const Chunk& ch = chunk_of(d, i);
      const std::size_t r = i % chunk_rows;
      if (!(ch.time[r] <= tlim)) continue;
      const double dist = std::sqrt(l2_squared(key, ch.keys + r * dim, dim));
      offer(static_cast<float>(dist) * (1.0f - 1e-6f), float_up(dist), i);
    }

    // The bound pass, in pieces of up to 64 blocks (1024 rows) within a chunk. The vectorised
    // loop computes only d2m = (estimate of |q^ - x^|^2) - slack; a row can matter (lb <= tau,
    // and ub < tau implies that) only if d2m <= (tau + eq + max err of the piece)^2, so the exact
    // bounds (with square roots) are computed for those rows alone.
    constexpr std::size_t kPiece = 64;
    std::int32_t dots[kPiece * kBlockRows];
    float d2m[kPiece * kBlockRows];
    const index_detail::QueryBytes qb{qs.data(), qu.data()};
    const std::size_t blocks_per_chunk = chunk_rows / kBlockRows;
    for (std::size_t b = 0; b < scan_blocks;) {
      const std::size_t c = b / blocks_per_chunk, cb = b % blocks_per_chunk;
      const std::size_t nb = std::min({kPiece, scan_blocks - b, blocks_per_chunk - cb});
      const Chunk& ch = *d.chunks[c];
      const std::size_t r0 = cb * kBlockRows, rows = nb * kBlockRows;
      kernels.dot(ch.codes + cb * groups * kGroupBytes, nb, groups, qb, ch.codesum + r0, dots);
      kernels.bound(dots, ch.scale + r0, ch.norm2 + r0, A, B, rows, d2m);
      const float* er = ch.err + r0;
      const float* bmax = ch.block_err + cb;
      const double* tm = ch.time + r0;
      const std::size_t i0 = c * chunk_rows + r0;
      for (std::size_t k16 = 0; k16 < nb; ++k16) {
        // Conservative per block: (tau + eq + the block's largest err)^2.
        const float t = tau + eq + bmax[k16];
        const float thr2 = t * t * (1.0f + 1e-6f);
        const float* v = d2m + k16 * kBlockRows;
        int any = 0;
        for (std::size_t l = 0; l < kBlockRows; ++l) any |= v[l] <= thr2;  // vectorisable
        if (!any) continue;
        for (std::size_t l = 0; l < kBlockRows; ++l) {
          const std::size_t j = k16 * kBlockRows + l;
          if (!(d2m[j] <= thr2) || !(tm[j] <= tlim)) continue;
          const float slack2 = 2.0f * kSlack * (A + ch.norm2[r0 + j]);
          const float e = eq + er[j];
          offer(std::sqrt(std::max(d2m[j], 0.0f)) - e, std::sqrt(d2m[j] + slack2) + e, i0 + j);
        }
      }
      b += nb;
    }
    g_stats.scanned = scan_blocks * kBlockRows;

    // Refinement: candidates by ascending lower bound, exact distances until the bound exceeds
    // the current k-th exact distance.
    cands.erase(std::remove_if(cands.begin(), cands.end(), [&](const Candidate& cd) { return cd.lb > tau; }),
                cands.end());
    std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
      return a.lb < b.lb || (a.lb == b.lb && a.index < b.index);
    });
    g_stats.candidates = cands.size();
    std::priority_queue<Scored> best;  // max-heap: worst of the k best on top
    for (const Candidate& cd : cands) {
      if (best.size() == k && static_cast<double>(cd.lb) > std::sqrt(best.top().first)) break;
      const Chunk& ch = chunk_of(d, cd.index);
      const double d2 = l2_squared(key, ch.keys + (cd.index % chunk_rows) * dim, dim);
      ++g_stats.refined;
      const Scored s{d2, cd.index};
      if (best.size() < k) {
        best.push(s);
      } else if (s < best.top()) {
        best.pop();
        best.push(s);
      }
    }
    std::vector<Scored> out;
    out.reserve(best.size());
    while (!best.empty()) {
      out.push_back(best.top());
      best.pop();
    }
    return finish(out, d);
  }

  std::vector<Match> brute_force(const float* key, std::size_t k, double tlim) const {
    const std::size_t n = count.load(std::memory_order_acquire);
    if (k == 0 || n == 0) return {};
    const Directory& d = *dir.load(std::memory_order_acquire);
    std::vector<Scored> all;
    for (std::size_t i = 0; i < n; ++i) {
      const Chunk& ch = chunk_of(d, i);
      const std::size_t r = i % chunk_rows;
      if (ch.time[r] <= tlim) all.push_back({l2_squared(key, ch.keys + r * dim, dim), i});
    }
    const std::size_t kk = std::min(k, all.size());
    std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(kk), all.end());
    all.resize(kk);
    return finish(all, d);
  }
};

namespace {
double time_limit(double t_query, double exclude_seconds) {
  if (std::isnan(t_query) || std::isnan(exclude_seconds)) {
    throw Error("database: query time or exclusion window is NaN", Error::Kind::BadInput);
  }
  const double tlim = t_query - exclude_seconds;
  if (std::isnan(tlim)) throw Error("database: query time minus exclusion window is undefined", Error::Kind::BadInput);
  return tlim;
}

void check_finite(const float* key, std::size_t dim) {
  for (std::size_t j = 0; j < dim; ++j) {
    if (!std::isfinite(key[j])) throw Error("database: query key has a non-finite value", Error::Kind::BadInput);
  }
}
}  // namespace

Database::Database(std::size_t dim, DatabaseConfig config) : impl_(std::make_unique<Impl>(dim, config)) {}
Database::~Database() = default;
Database::Database(Database&&) noexcept = default;
Database& Database::operator=(Database&&) noexcept = default;

std::size_t Database::dim() const noexcept { return impl_->dim; }
std::size_t Database::size() const noexcept { return impl_->count.load(std::memory_order_acquire); }
std::string Database::kernel_name() const { return impl_->kernels.name; }
const MapOrigin& Database::origin() const noexcept { return impl_->origin; }
void Database::set_origin(MapOrigin origin) { impl_->origin = std::move(origin); }

std::size_t Database::memory_bytes() const {
  std::lock_guard<std::mutex> lock(impl_->write_mutex);
  std::size_t total = 0;
  for (const auto& ch : impl_->chunks) {
    total += ch->bytes;
    for (const auto& p : ch->payload) total += p.capacity() * sizeof(float);
  }
  return total;
}
QueryStats Database::query_stats() noexcept { return g_stats; }

std::size_t Database::add(const std::vector<float>& key, FrameId frame, double time,
                          const std::optional<Eigen::Matrix4d>& pose, std::vector<float> payload) {
  if (key.size() != impl_->dim) {
    throw Error("database: key has " + std::to_string(key.size()) + " values, the database holds " +
                    std::to_string(impl_->dim) + "-d keys",
                Error::Kind::BadInput);
  }
  return impl_->add(key.data(), frame, time, pose, std::move(payload));
}

std::size_t Database::add(const float* key, FrameId frame, double time,
                          const std::optional<Eigen::Matrix4d>& pose, std::vector<float> payload) {
  return impl_->add(key, frame, time, pose, std::move(payload));
}

std::vector<Match> Database::query(const std::vector<float>& key, std::size_t k, double t_query,
                                   double exclude_seconds) const {
  if (key.size() != impl_->dim) {
    throw Error("database: query key has " + std::to_string(key.size()) + " values, expected " +
                    std::to_string(impl_->dim),
                Error::Kind::BadInput);
  }
  return query(key.data(), k, t_query, exclude_seconds);
}

std::vector<Match> Database::query(const float* key, std::size_t k, double t_query,
                                   double exclude_seconds) const {
  check_finite(key, impl_->dim);
  return impl_->query(key, k, time_limit(t_query, exclude_seconds));
}

std::vector<Match> Database::query_brute_force(const float* key, std::size_t k, double t_query,
                                               double exclude_seconds) const {
  return impl_->brute_force(key, k, time_limit(t_query, exclude_seconds));
}

namespace {
void check_index(std::size_t i, std::size_t n) {
  if (i >= n) {
    throw Error("database: entry " + std::to_string(i) + " out of range (size " + std::to_string(n) + ")",
                Error::Kind::BadInput);
  }
}
}  // namespace

Entry Database::entry(std::size_t index) const {
  check_index(index, size());
  const Chunk& ch = impl_->chunk_of(*impl_->dir.load(std::memory_order_acquire), index);
  const std::size_t r = index % impl_->chunk_rows;
  Entry e{ch.frame[r], ch.time[r], std::nullopt};
  if (ch.has_pose[r]) {
    Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 4; ++b) P(a, b) = ch.pose[r * 12 + std::size_t(a * 4 + b)];
    }
    e.pose = P;
  }
  return e;
}

double Database::time(std::size_t index) const {
  check_index(index, size());
  return impl_->chunk_of(*impl_->dir.load(std::memory_order_acquire), index).time[index % impl_->chunk_rows];
}

FrameId Database::frame(std::size_t index) const {
  check_index(index, size());
  return impl_->chunk_of(*impl_->dir.load(std::memory_order_acquire), index).frame[index % impl_->chunk_rows];
}

const float* Database::key(std::size_t index) const {
  check_index(index, size());
  const Chunk& ch = impl_->chunk_of(*impl_->dir.load(std::memory_order_acquire), index);
  return ch.keys + (index % impl_->chunk_rows) * impl_->dim;
}

const std::vector<float>& Database::payload(std::size_t index) const {
  check_index(index, size());
  const Chunk& ch = impl_->chunk_of(*impl_->dir.load(std::memory_order_acquire), index);
  return ch.payload[index % impl_->chunk_rows];
}

// ---- Re-ranking ----------------------------------------------------------------------------------

std::vector<Ranked> rerank(const std::vector<Match>& candidates,
                           const std::function<double(FrameId)>& similarity) {
  std::vector<Ranked> out;
  out.reserve(candidates.size());
  for (const Match& m : candidates) out.push_back({m.frame, m.index, m.distance, similarity(m.frame)});
  std::stable_sort(out.begin(), out.end(), [](const Ranked& a, const Ranked& b) {
    return a.score > b.score || (a.score == b.score && a.key_distance < b.key_distance);
  });
  return out;
}

std::vector<Ranked> retrieve(const Database& db, const std::vector<float>& key, std::size_t k,
                             const RetrievalTraits& traits,
                             const std::function<double(FrameId)>& similarity, double t_query,
                             double exclude_seconds) {
  if (traits.key_is_final || !similarity) {
    std::vector<Ranked> out;
    for (const Match& m : db.query(key, k, t_query, exclude_seconds)) {
      out.push_back({m.frame, m.index, m.distance, -m.distance});
    }
    return out;
  }
  const std::size_t c = std::max<std::size_t>(k, static_cast<std::size_t>(std::max(traits.candidates, 1)));
  auto out = rerank(db.query(key, c, t_query, exclude_seconds), similarity);
  if (out.size() > k) out.resize(k);
  return out;
}

std::vector<Ranked> retrieve(const Database& db, const std::vector<std::vector<float>>& keys, std::size_t k,
                             const RetrievalTraits& traits,
                             const std::function<double(FrameId)>& similarity, double t_query,
                             double exclude_seconds) {
  if (keys.empty()) throw Error("database: no query key", Error::Kind::BadInput);
  if (keys.size() == 1) return retrieve(db, keys[0], k, traits, similarity, t_query, exclude_seconds);
  const bool final_key = traits.key_is_final || !similarity;
  const std::size_t c =
      final_key ? k : std::max<std::size_t>(k, static_cast<std::size_t>(std::max(traits.candidates, 1)));
  // The c nearest of every key hold the c nearest by the smallest distance over the keys.
  std::vector<Match> merged;
  for (const auto& key : keys)
    for (const Match& m : db.query(key, c, t_query, exclude_seconds)) {
      auto it = std::find_if(merged.begin(), merged.end(), [&](const Match& x) { return x.index == m.index; });
      if (it == merged.end()) merged.push_back(m);
      else it->distance = std::min(it->distance, m.distance);
    }
  std::sort(merged.begin(), merged.end(), [](const Match& a, const Match& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
  });
  if (merged.size() > c) merged.resize(c);
  std::vector<Ranked> out;
  if (final_key) {
    for (const Match& m : merged) out.push_back({m.frame, m.index, m.distance, -m.distance});
    return out;
  }
  out = rerank(merged, similarity);
  if (out.size() > k) out.resize(k);
  return out;
}

}  // namespace dsc
