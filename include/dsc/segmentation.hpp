#pragma once
// Egocentric segmentation (paper, Sec. III-A): Ns sectors x Nr rings out to Lmax.
//
// Polar coordinates lambda = sqrt(x^2 + y^2), theta = atan2(y, x) mapped to [0, 2*pi).
// Ring j (0-based) holds lambda in [j*Lmax/Nr, (j+1)*Lmax/Nr); sector i holds theta in
// [i*2pi/Ns, (i+1)*2pi/Ns). Bins are closed below and open above, so a point exactly on an
// edge belongs to the bin that starts there; the outermost ring also holds lambda == Lmax.
// Points with lambda > Lmax are dropped, as are non-finite points.
// Segment index = sector * Nr + ring (sector-major), Ns*Nr segments in all.
#include <cstdint>
#include <vector>

#include "dsc/point_cloud.hpp"

namespace dsc {

struct SegmentationConfig {
  int num_sectors = 60;     // Ns
  int num_rings = 20;       // Nr
  double max_range = 60.0;  // Lmax, metres

  int num_segments() const { return num_sectors * num_rings; }
  void validate() const;  // throws dsc::Error on non-positive values
};

constexpr std::int32_t kNoSegment = -1;

// Segment index of one point, kNoSegment if beyond Lmax or not finite.
std::int32_t segment_of(float x, float y, const SegmentationConfig& config);

// Segment index of every point (kNoSegment where dropped).
std::vector<std::int32_t> segment_indices(const PointCloud& cloud, const SegmentationConfig& config);

}  // namespace dsc
