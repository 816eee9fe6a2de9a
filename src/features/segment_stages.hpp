#pragma once
// Internal to dsc (src/features): compute_segment_features() as its two stages, for the per-stage
// benchmark (bench/bench_describe_stages.cpp).
#include <cstddef>
#include <cstdint>

#include "dsc/features.hpp"

namespace dsc::detail {

// Stage 1, binning: codes[i] = the segment of points[i] (segment_of), kNoSegment where it is
// dropped or its z is not finite (segment_indices).
void segment_codes(const Point* points, std::size_t count, const SegmentationConfig& config, std::int32_t* codes);

// Stage 2, moments and eigenvalues: per segment its sums relative to its first point (double),
// the centroid, the population covariance and its eigenvalues (Eigen's closed form).
// Together with stage 1 the same values, bit for bit, as compute_segment_features (one pass).
SegmentFeatures features_from_codes(const Point* points, std::size_t count, const std::int32_t* codes,
                                    const FeatureConfig& config);

}  // namespace dsc::detail
