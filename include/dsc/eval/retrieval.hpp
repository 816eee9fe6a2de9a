#pragma once
// Retrieval evaluation: top-k recall along a sequence (SSC eval_top1 / PointNetVLAD protocol) and
// the paper's Table "time" (index over all test frames' keys, 10 random top-1 queries).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dsc/method.hpp"
#include "dsc/progress.hpp"
#include "dsc/trajectory.hpp"

namespace dsc::eval {

struct RecallConfig {
  double match_radius_m = 5.0;  // a retrieved frame within this x-z distance is a true match (SSC)
  int exclude_frames = 50;      // query i searches the frames j < i - exclude_frames (SSC)
  double exclude_seconds = 0;   // additionally skip frames with |t_i - t_j| <= this (0: off)
  int candidates = 25;          // ranked list length kept per query (SSC: 25)
  // top 1 %: k = max(1, round(percent / 100 * number of frames of the sequence)) (PointNetVLAD)
  double percent = 1.0;
};

struct RecallResult {
  std::size_t queries = 0;  // queries with at least one true match in their database
  std::size_t hits_at_1 = 0;
  std::size_t hits_at_percent = 0;
  std::size_t k_percent = 1;
  std::vector<std::size_t> hits_at_k;  // hits_at_k[k-1]: a true match among the first k, k <= candidates
  double recall_at_1() const { return queries ? double(hits_at_1) / double(queries) : 0.0; }
  double recall_at_percent() const { return queries ? double(hits_at_percent) / double(queries) : 0.0; }
};

// Ranks, for every frame with a true match, the database frames by the method: exact L2 search
// over the keys (brute force; keys are small), then, when key_is_final is false, the top
// `traits.candidates` (at least the list length needed) re-ranked by similarity(). descriptors[i]
// is frame i's descriptor (all frames of the sequence must be described).
RecallResult evaluate_recall(const Method& method, const std::vector<Descriptor>& descriptors,
                             const Trajectory& trajectory, const RecallConfig& config = {},
                             int threads = 2, const ProgressFn& progress = {});

// The paper's Table "time".
struct TimingConfig {
  int queries = 10;           // random query frames (paper: 10)
  std::uint64_t seed = 0;     // which frames
  // Keys of at most this dimension go into a nanoflann KD-tree (fast in low dimension, e.g. the
  // 20-d ring key); larger ones into FAISS IndexFlatL2 (exact; a KD-tree is no better than a scan
  // at 192-256 d, toolchain.md).
  int kdtree_max_dim = 32;
  int exclude_self = 1;       // drop the query's own frame from its answer
};

struct TimingResult {
  std::string method;
  std::string size;           // descriptor size as the paper writes it: "20x60", "256"
  std::string index;          // "nanoflann KD-tree" | "FAISS IndexFlatL2"
  std::size_t database = 0;   // keys indexed
  std::size_t key_dim = 0;
  double build_s = 0;         // KDTree/s
  double one_frame_ms = 0;    // mean time of one query (search + re-rank), ms
  double total_s = 0;         // build + all queries
  double avg_s = 0;           // total / queries
  double describe_ms = 0;     // descriptor extraction per frame (from the harness stats; 0 if unknown)
  std::vector<std::size_t> answers;  // top-1 database index of each query
  std::vector<std::size_t> query_ids;
};

// database: every test frame's descriptor (keys must all have one dimension). Queries are drawn
// from the database itself (seeded), answered top-1 over all other entries.
TimingResult time_retrieval(const Method& method, const std::vector<const Descriptor*>& database,
                            const TimingConfig& config = {});

}  // namespace dsc::eval
