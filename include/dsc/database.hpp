#pragma once
// The place database of online loop closure: stores one key vector per frame (with its frame id,
// timestamp and optional pose) and answers exact k-nearest-neighbour queries in L2 that skip the
// frames of the last T seconds.
//
// Exact and fast: every key is also stored quantised to int8 (one scale per vector) in a layout
// for SIMD dot products (AVX-512 VNNI, AVX2 or portable code, chosen at run time). With the exact
// quantisation error e_x = |x - x^| of every vector and e_q of the query, the triangle inequality
// gives  |q^ - x^| - e_q - e_x <= |q - x| <= |q^ - x^| + e_q + e_x.  One pass over the int8 codes
// yields these bounds; the k-th smallest upper bound is a threshold, and every vector whose lower
// bound is within it is re-ranked with the exact float distance (in double). The answer is the
// exact top-k, not an approximation (see docs/database.md for the proof and the numbers).
//
// Concurrency: any number of threads may query while ONE thread at a time adds (adds are
// serialised by an internal mutex). Storage is append-only in chunks that never move; a reader
// sees a consistent prefix of the adds (the size is published with release/acquire). Readers
// never take a lock.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/distance.hpp"  // l2_squared: the reference metric of the database

#include "dsc/method.hpp"

namespace dsc {

using FrameId = std::int64_t;

struct DatabaseConfig {
  // Rows per storage chunk (rounded up to a multiple of 16). Chunks are allocated whole and never
  // move, so readers need no lock; 4096 rows of 256-d are ~5 MiB: small enough not to waste
  // memory on small maps, large enough that the chunk directory stays tiny.
  std::size_t chunk_rows = 4096;

  // Kernel of the quantised pass. Auto: the fastest the CPU supports (AVX-512 VNNI > AVX2 >
  // portable). The others force one (tests compare them; a kernel the CPU lacks is an error).
  enum class Kernel { Auto, Portable, Avx2, Avx512Vnni };
  Kernel kernel = Kernel::Auto;
};

// One answer of a query: the stored frame, its exact L2 distance to the query key (not squared)
// and its position in the database (insertion order).
struct Match {
  FrameId frame = 0;
  double distance = 0.0;
  std::size_t index = 0;
};

// What is stored next to a key.
struct Entry {
  FrameId frame = 0;
  double time = 0.0;
  std::optional<Eigen::Matrix4d> pose;
};

// Which method made a map's keys, saved with the map so that a map is continued only by the
// method and model that made it (check_map_origin). `method` is Method::name() ("dsc",
// "dsc-yaw8", "sc", "pointnetvlad", ...), `made_from` what the method was made from
// (method_made_from: "model <FNV-1a of the model file>", "random-init SEED" or "default").
// Empty: unknown (a map saved without one, or a file of format version 1).
struct MapOrigin {
  std::string method;
  std::string made_from;

  bool known() const noexcept { return !method.empty(); }
  // "method dsc, model 0123456789abcdef" (or "unknown").
  std::string text() const;
  bool operator==(const MapOrigin& o) const noexcept { return method == o.method && made_from == o.made_from; }
  bool operator!=(const MapOrigin& o) const noexcept { return !(*this == o); }
};

// Counters of the last query on the calling thread (to explain speed; see query_stats()).
struct QueryStats {
  std::size_t scanned = 0;     // rows whose int8 bounds were computed
  std::size_t candidates = 0;  // rows whose lower bound passed the final threshold
  std::size_t refined = 0;     // rows whose exact distance was computed
};

class Database {
 public:
  explicit Database(std::size_t dim, DatabaseConfig config = {});
  ~Database();
  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  std::size_t dim() const noexcept;
  std::size_t size() const noexcept;  // published entries (safe to call while a writer adds)

  // Appends one entry; returns its index. key.size() must equal dim(); keys must be finite.
  // `payload` is opaque per-entry data kept and saved with the entry (the CLI stores a method's
  // full descriptor there, for re-ranking after --load-db). Thread-safe against queries.
  std::size_t add(const std::vector<float>& key, FrameId frame, double time,
                  const std::optional<Eigen::Matrix4d>& pose = std::nullopt,
                  std::vector<float> payload = {});
  // The same from dim() floats at `key`.
  std::size_t add(const float* key, FrameId frame, double time,
                  const std::optional<Eigen::Matrix4d>& pose = std::nullopt,
                  std::vector<float> payload = {});

  // Exact k nearest stored keys by L2, ascending distance (ties: lower index first), among the
  // entries whose timestamp is <= t_query - exclude_seconds. Defaults: every entry. Returns
  // fewer than k matches when fewer entries qualify. Safe to call from many threads at once.
  std::vector<Match> query(const std::vector<float>& key, std::size_t k,
                           double t_query = std::numeric_limits<double>::infinity(),
                           double exclude_seconds = 0.0) const;
  std::vector<Match> query(const float* key, std::size_t k,
                           double t_query = std::numeric_limits<double>::infinity(),
                           double exclude_seconds = 0.0) const;

  // The same answer computed by plain exact brute force (double precision, every row): the
  // reference that tests and benchmarks compare against.
  std::vector<Match> query_brute_force(const float* key, std::size_t k,
                                       double t_query = std::numeric_limits<double>::infinity(),
                                       double exclude_seconds = 0.0) const;

  Entry entry(std::size_t index) const;                     // index < size()
  double time(std::size_t index) const;                     // entry(index).time, cheaper
  FrameId frame(std::size_t index) const;                   // entry(index).frame, cheaper
  const float* key(std::size_t index) const;                // dim() floats; index < size()
  const std::vector<float>& payload(std::size_t index) const;  // index < size()

  // Counters of the calling thread's last query().
  static QueryStats query_stats() noexcept;

  // Bytes allocated for entries (whole chunks, payloads included).
  std::size_t memory_bytes() const;

  // The kernel queries use ("avx512-vnni", "avx2", "portable").
  std::string kernel_name() const;

  // The method that made the keys (loaded with the map, saved with it). Set it before sharing
  // the database between threads: set_origin() is not synchronised with save().
  const MapOrigin& origin() const noexcept;
  void set_origin(MapOrigin origin);

  // Versioned, checksummed binary file (layout in docs/database.md), written atomically, with
  // origin() or the origin given. A missing, truncated or corrupt file is a dsc::Error naming
  // it. Safe while a writer adds: it saves the prefix published when save() starts. Files of
  // format version 1 (no origin) load with an unknown origin.
  void save(const std::filesystem::path& path) const;
  void save(const std::filesystem::path& path, const MapOrigin& origin) const;
  static Database load(const std::filesystem::path& path, DatabaseConfig config = {});

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Whether `map` (loaded from `map_path`) may be continued by the method `run`: throws dsc::Error
// (BadInput) naming the file and both origins when it was made by another method or model (its
// keys are not comparable with the run's, whatever their dimension). A map of unknown origin
// cannot be checked: it is accepted, and the returned warning says so (empty when checked).
std::string check_map_origin(const MapOrigin& map, const MapOrigin& run, const std::string& map_path);

// CRC-32 (IEEE 802.3, reflected 0xEDB88320), as zlib's crc32(); `crc` continues a running value.
std::uint32_t crc32(const void* data, std::size_t bytes, std::uint32_t crc = 0) noexcept;

// ---- Re-ranking for methods whose key distance is not their final similarity ----------------

struct Ranked {
  FrameId frame = 0;
  std::size_t index = 0;
  double key_distance = 0.0;  // L2 in key space
  double score = 0.0;         // the method's similarity (higher = same place)
};

// Scores every candidate with `similarity(frame)` and sorts by descending score (ties: smaller
// key distance first).
std::vector<Ranked> rerank(const std::vector<Match>& candidates,
                           const std::function<double(FrameId)>& similarity);

// Retrieval as a method wants it: key_is_final -> the k nearest keys with score = -distance;
// otherwise traits.candidates nearest keys re-ranked by `similarity`, the best k kept.
std::vector<Ranked> retrieve(const Database& db, const std::vector<float>& key, std::size_t k,
                             const RetrievalTraits& traits,
                             const std::function<double(FrameId)>& similarity,
                             double t_query = std::numeric_limits<double>::infinity(),
                             double exclude_seconds = 0.0);
// The same with several query keys (Method::query_keys): each key is searched, a stored entry's
// key distance is its smallest over the keys, and the candidates are the entries nearest by it.
std::vector<Ranked> retrieve(const Database& db, const std::vector<std::vector<float>>& keys, std::size_t k,
                             const RetrievalTraits& traits,
                             const std::function<double(FrameId)>& similarity,
                             double t_query = std::numeric_limits<double>::infinity(),
                             double exclude_seconds = 0.0);

// ---- Approximate search for very large maps (FAISS IVF-Flat) ---------------------------------

struct ApproximateConfig {
  // Inverted lists (k-means cells). ~sqrt(n) .. 4 sqrt(n) is FAISS's advice; 1024 suits 1 M.
  std::size_t nlist = 1024;
  // Cells visited per query: the recall/speed knob (recall@1 measured in docs/database.md).
  std::size_t nprobe = 16;
  // Points k-means trains on (a seeded sample of the database; FAISS wants >= 39 per cell).
  std::size_t train_size = 65536;
  std::uint64_t seed = 1;
};

// IVF-Flat over a Database's keys (the Database keeps ids, times, poses and persistence). Built
// once from the entries present, then extended with sync() as the database grows (no retraining).
// Distances of returned matches are exact; only the candidate set is approximate.
class ApproximateIndex {
 public:
  ApproximateIndex(const Database& db, ApproximateConfig config = {});
  ~ApproximateIndex();
  ApproximateIndex(const ApproximateIndex&) = delete;
  ApproximateIndex& operator=(const ApproximateIndex&) = delete;

  // Adds the database entries added since the last build/sync. Not concurrent with query().
  void sync();
  std::size_t size() const noexcept;

  std::vector<Match> query(const float* key, std::size_t k,
                           double t_query = std::numeric_limits<double>::infinity(),
                           double exclude_seconds = 0.0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsc
