#pragma once
// The one interface that DSC and every baseline implement, so that the evaluation harness, the
// database and the CLI treat them alike.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/point_cloud.hpp"

namespace dsc {

// A frame before the one being described, for methods that pool over a sequence (Locus).
struct PastFrame {
  PointCloud cloud;
  // Its sensor pose in the described frame's sensor frame: maps its points into that frame
  // (T_now^-1 T_past of the sequence's poses).
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
};

// A method's description of one scan. `values` is the method's own representation (row-major
// rows x cols: DSC's 256-d vector is 1 x 256, Scan Context's image 20 x 60, ...). `key` is the
// vector that retrieval indexes with exact L2 search: DSC's key is its descriptor, Scan
// Context's is its ring key. Methods may keep extra per-descriptor data in `aux` (e.g. a mask).
struct Descriptor {
  std::uint32_t rows = 0;
  std::uint32_t cols = 0;
  std::vector<float> values;
  std::vector<float> key;
  std::vector<float> aux;

  bool empty() const noexcept { return values.empty(); }
};

// How retrieval should use a method's keys.
struct RetrievalTraits {
  // True: L2 distance between keys is the method's own distance (similarity = -L2 or a
  // monotone function of it), so top-1 by key search is final. False: key search gives
  // `candidates` candidates that are re-ranked with similarity() (Scan Context's ring key).
  // kAllCandidates: a pairwise method (SGPR), whose key only indexes the map; similarity()
  // scores every candidate.
  static constexpr int kAllCandidates = std::numeric_limits<int>::max();
  bool key_is_final = true;
  int candidates = 10;
};

class Method {
 public:
  virtual ~Method() = default;

  virtual std::string name() const = 0;  // "dsc", "sc", "isc", "m2dp", "iris"

  // Describe one scan (LiDAR frame). Must be safe to call concurrently from several threads.
  virtual Descriptor describe(const PointCloud& cloud) const = 0;

  // Higher means more likely the same place. For distance-based methods: -distance.
  virtual double similarity(const Descriptor& a, const Descriptor& b) const = 0;

  virtual RetrievalTraits retrieval() const { return {}; }

  // How many previous frames of a sequence describe_with_past() reads; 0 (the default): the
  // method describes a scan alone. Callers that stream a sequence (the evaluation harness) hand
  // them over; describe() alone is the same scan with no previous frame.
  virtual int past_frames() const { return 0; }
  // describe(cloud) given the frames before it, the nearest first (past[0] is the previous frame;
  // fewer than past_frames() at the start of a sequence). Same thread-safety as describe().
  virtual Descriptor describe_with_past(const PointCloud& cloud, const std::vector<PastFrame>& /*past*/) const {
    return describe(cloud);
  }

  // The keys a query searches a map with. The map stores each frame's `key`; a stored frame's key
  // distance to the query is the smallest over these. Default: the key alone. DSC with yaw
  // hypotheses searches with the descriptor of each heading (DscMethod::with_yaw_hypotheses).
  virtual std::vector<std::vector<float>> query_keys(const Descriptor& d) const { return {d.key}; }

  // Yaw (radians) of b's sensor in a's frame where the method can estimate it (Scan Context's
  // column shift); nullopt where it cannot.
  virtual std::optional<double> relative_yaw(const Descriptor& /*a*/, const Descriptor& /*b*/) const {
    return std::nullopt;
  }

  // The descriptor distance (-similarity) within which a loop candidate is worth verifying by
  // registration, where one was chosen for this method (the shipped DSC model's file holds one);
  // nullopt: none (every candidate is registered).
  virtual std::optional<double> loop_threshold() const { return std::nullopt; }
};

using MethodPtr = std::shared_ptr<const Method>;

}  // namespace dsc
