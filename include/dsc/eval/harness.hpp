#pragma once
// The evaluation harness: describe every needed frame of a FrameSource once for a list of
// methods (each frame loaded and perturbed once, then given to every method whose descriptor is
// not cached yet), with an on-disk descriptor cache, and score pairs with Method::similarity.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/perturb.hpp"
#include "dsc/frame_source.hpp"
#include "dsc/method.hpp"
#include "dsc/progress.hpp"

namespace dsc::eval {

// A method with the identity of its configuration: `fingerprint` changes whenever anything that
// changes its descriptors changes (config fields, model file contents), so cached descriptors of
// another configuration are never reused.
struct MethodEntry {
  std::string name;
  MethodPtr method;
  std::string fingerprint;  // short hex hash, see fingerprint()
};

// FNV-1a 64 of `text` as 16 hex digits.
std::string fingerprint(const std::string& text);
// FNV-1a 64 of a file's bytes (throws dsc::Error when unreadable).
std::string file_fingerprint(const std::filesystem::path& path);

// Descriptor cache entries (".desc", magic "DSCC" v1: rows, cols, sizes, values + key + aux,
// checksum; docs/io.md). read returns nullopt when the file is absent, too short, or not an entry
// of this version (a stale cache entry); entries written with the older magic "DSCD" are read.
void write_descriptor(const std::filesystem::path& path, const Descriptor& d);  // atomic
std::optional<Descriptor> read_descriptor(const std::filesystem::path& path);

// On-disk cache: ROOT/<method>-<fingerprint>/<source id>/<perturbation tag>/<frame>.desc
class DescriptorCache {
 public:
  explicit DescriptorCache(std::filesystem::path root) : root_(std::move(root)) {}
  std::filesystem::path path(const MethodEntry& m, const std::string& source_id,
                             const PerturbConfig& perturbation, std::size_t frame) const;
  std::optional<Descriptor> load(const MethodEntry& m, const std::string& source_id,
                                 const PerturbConfig& perturbation, std::size_t frame) const;
  void store(const MethodEntry& m, const std::string& source_id, const PerturbConfig& perturbation,
             std::size_t frame, const Descriptor& d) const;
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

struct DescribeOptions {
  std::filesystem::path cache_dir;  // empty: no cache
  int threads = 2;                  // worker threads (frames in parallel); 1 = inline
  PerturbConfig perturbation;       // applied to every described frame (seeded per frame)
};

struct DescribeStats {
  std::size_t frames = 0;   // frames requested
  std::size_t loaded = 0;   // frames read from the source (some method missed the cache)
  double load_seconds = 0;  // summed over threads: FrameSource::frame + perturbation
  struct PerMethod {
    std::size_t computed = 0;
    std::size_t cached = 0;
    double describe_seconds = 0;  // summed over threads
    double ms_per_frame() const { return computed ? 1e3 * describe_seconds / static_cast<double>(computed) : 0.0; }
  };
  std::vector<PerMethod> methods;  // aligned with the method list
};

// result[m][frame] is method m's descriptor of `frame` for every frame in `frames` (others are
// left empty); result[m].size() == source.size(). `source_id` names the source in the cache
// (e.g. "sim-08-<hash>"; defaults to source.name() when empty). Throws dsc::Error for a frame
// index out of range; exceptions of FrameSource/Method propagate.
std::vector<std::vector<Descriptor>> describe_frames(const FrameSource& source, std::string source_id,
                                                     const std::vector<MethodEntry>& methods,
                                                     const std::vector<std::uint32_t>& frames,
                                                     const DescribeOptions& options,
                                                     const ProgressFn& progress = {},
                                                     DescribeStats* stats = nullptr);

// Fills the cache for several perturbations in one pass: each frame is loaded once (rendering a
// simulated frame costs more than describing it) and described under every perturbation whose
// descriptor is not cached yet. Nothing is returned (needs options.cache_dir); stats[p] per
// perturbation when given.
void prefetch_descriptors(const FrameSource& source, std::string source_id, const std::vector<MethodEntry>& methods,
                          const std::vector<std::uint32_t>& frames, const std::vector<PerturbConfig>& perturbations,
                          const DescribeOptions& options, const ProgressFn& progress = {},
                          std::vector<DescribeStats>* stats = nullptr);

// The previous frames (dsc::past_frames) as frame `frame`'s perturbation sees them: each cloud perturbed with the
// draw of `frame` (the same yaw and occluded sector for the whole window, as a sensor mounted
// that way), each pose turned by that yaw (R T R^T).
std::vector<PastFrame> perturb_past(const std::vector<PastFrame>& past, const PerturbConfig& perturbation,
                                    std::size_t frame);

// similarity(query_desc[p.query], database_desc[p.database]) for each pair, `threads` threads.
// NaN similarities become -inf (never a match). Throws dsc::Error (Internal) when a needed
// descriptor is missing.
std::vector<double> score_pairs(const Method& method, const std::vector<Descriptor>& query_desc,
                                const std::vector<Descriptor>& database_desc,
                                const std::vector<Pair>& pairs, int threads = 2,
                                const ProgressFn& progress = {});

// Runs fn(i) for i in [0, n) on `threads` threads (dynamic scheduling); the first exception is
// rethrown after all workers stopped.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace dsc::eval
