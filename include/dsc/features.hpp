#pragma once
// Segment features (paper, Sec. III-B): per segment its centroid and the eigenvalues of its
// covariance, computed in one pass (sums and outer products per segment). The fixed Ns x Nr table
// is the boundary between geometry and learning: the network consumes it, training caches it.
#include <cstdint>
#include <vector>

#include "dsc/point_cloud.hpp"
#include "dsc/segmentation.hpp"

namespace dsc {

struct FeatureConfig {
  SegmentationConfig segmentation;
  // A segment counts (mask = 1) when it holds at least this many points. Fewer than 3 points
  // give a rank-deficient covariance; 5 keeps eigenvalues from being dominated by noise of a
  // handful of returns while losing few far segments (see notes/README).
  int min_points = 5;
};

struct SegmentFeatures {
  int num_sectors = 0;
  int num_rings = 0;
  // All have num_sectors * num_rings rows (segment index = sector * Nr + ring).
  std::vector<float> centroids;    // 3 floats a segment: x, y, z (metres, LiDAR frame)
  std::vector<float> eigenvalues;  // 3 floats a segment: lambda1 >= lambda2 >= lambda3 >= 0 (m^2)
  // 1 float a segment: the z of its highest point (metres, LiDAR frame), 0 where counts == 0.
  // Scan Context's bin value; the network reads it only with NetworkConfig::max_height_unit > 0.
  std::vector<float> max_z;
  std::vector<std::uint32_t> counts;  // points per segment
  std::vector<std::uint8_t> mask;     // 1 where counts >= min_points

  int num_segments() const { return num_sectors * num_rings; }
  int num_valid() const;

  // The all-empty table of a num_sectors x num_rings grid (zeros, mask 0).
  static SegmentFeatures empty(int num_sectors, int num_rings);
};

SegmentFeatures compute_segment_features(const PointCloud& cloud, const FeatureConfig& config = {});
// The same over `count` points at `points` (labels are not read), without a PointCloud to hold
// them: what a caller whose points already lie in the Point layout uses to avoid a copy.
SegmentFeatures compute_segment_features(const Point* points, std::size_t count, const FeatureConfig& config = {});

}  // namespace dsc
