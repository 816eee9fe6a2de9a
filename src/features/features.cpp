#include "dsc/features.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "dsc/error.hpp"
#include "polar_grid.hpp"
#include "segment_stages.hpp"

namespace dsc {

SegmentFeatures SegmentFeatures::empty(int num_sectors, int num_rings) {
  SegmentFeatures f;
  f.num_sectors = num_sectors;
  f.num_rings = num_rings;
  const auto S = static_cast<std::size_t>(f.num_segments());
  f.centroids.assign(3 * S, 0.f);
  f.eigenvalues.assign(3 * S, 0.f);
  f.max_z.assign(S, 0.f);
  f.counts.assign(S, 0);
  f.mask.assign(S, 0);
  return f;
}

int SegmentFeatures::num_valid() const {
  int n = 0;
  for (auto m : mask) n += m ? 1 : 0;
  return n;
}

namespace {
// Running sums of one segment, relative to a per-segment reference point (the first point seen)
// so that second moments do not lose precision to large coordinates.
struct Accumulator {
  double ref[3] = {0, 0, 0};
  double s[3] = {0, 0, 0};
  double ss[6] = {0, 0, 0, 0, 0, 0};  // xx xy xz yy yz zz
  float max_z = 0.f;
  std::uint32_t n = 0;
};

inline void add_point(Accumulator& a, const Point& p) {
  if (a.n == 0) {
    a.ref[0] = p.x;
    a.ref[1] = p.y;
    a.ref[2] = p.z;
    a.max_z = p.z;
  }
  a.max_z = std::max(a.max_z, p.z);
  const double dx = p.x - a.ref[0], dy = p.y - a.ref[1], dz = p.z - a.ref[2];
  a.s[0] += dx;
  a.s[1] += dy;
  a.s[2] += dz;
  a.ss[0] += dx * dx;
  a.ss[1] += dx * dy;
  a.ss[2] += dx * dz;
  a.ss[3] += dy * dy;
  a.ss[4] += dy * dz;
  a.ss[5] += dz * dz;
  ++a.n;
}

// Centroids, heights and eigenvalues from the per-segment sums.
SegmentFeatures finish(const std::vector<Accumulator>& acc, const FeatureConfig& config);

void check_inputs(const Point* points, std::size_t count, const FeatureConfig& config) {
  if (count > 0 && points == nullptr) throw Error("features: null points with a non-zero count");
  config.segmentation.validate();
  if (config.min_points < 1) throw Error("features: min_points must be at least 1");
}

}  // namespace

SegmentFeatures compute_segment_features(const PointCloud& cloud, const FeatureConfig& config) {
  return compute_segment_features(cloud.points.data(), cloud.size(), config);
}

SegmentFeatures compute_segment_features(const Point* points, std::size_t count, const FeatureConfig& config) {
  check_inputs(points, count, config);
  const auto& seg = config.segmentation;
  std::vector<Accumulator> acc(static_cast<std::size_t>(seg.num_segments()));
  const detail::PolarGrid grid(seg);

  grid.for_each(points, count, [&](std::size_t i, std::int32_t s) {
    if (s != kNoSegment && std::isfinite(points[i].z)) add_point(acc[static_cast<std::size_t>(s)], points[i]);
  });
  return finish(acc, config);
}

namespace {

SegmentFeatures finish(const std::vector<Accumulator>& acc, const FeatureConfig& config) {
  const auto& seg = config.segmentation;
  const int S = seg.num_segments();
  SegmentFeatures f = SegmentFeatures::empty(seg.num_sectors, seg.num_rings);

  for (int s = 0; s < S; ++s) {
    const Accumulator& a = acc[static_cast<std::size_t>(s)];
    f.counts[static_cast<std::size_t>(s)] = a.n;
    if (a.n == 0) continue;
    const double n = a.n;
    const double m[3] = {a.s[0] / n, a.s[1] / n, a.s[2] / n};
    for (int k = 0; k < 3; ++k) f.centroids[static_cast<std::size_t>(3 * s + k)] = static_cast<float>(a.ref[k] + m[k]);
    f.max_z[static_cast<std::size_t>(s)] = a.max_z;
    if (static_cast<int>(a.n) < config.min_points) continue;
    // Population covariance (divide by n): E[dd^T] - m m^T.
    Eigen::Matrix3d C;
    C(0, 0) = a.ss[0] / n - m[0] * m[0];
    C(0, 1) = C(1, 0) = a.ss[1] / n - m[0] * m[1];
    C(0, 2) = C(2, 0) = a.ss[2] / n - m[0] * m[2];
    C(1, 1) = a.ss[3] / n - m[1] * m[1];
    C(1, 2) = C(2, 1) = a.ss[4] / n - m[1] * m[2];
    C(2, 2) = a.ss[5] / n - m[2] * m[2];
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(C, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = solver.eigenvalues();  // ascending
    for (int k = 0; k < 3; ++k)
      f.eigenvalues[static_cast<std::size_t>(3 * s + k)] = static_cast<float>(std::max(0.0, ev(2 - k)));
    f.mask[static_cast<std::size_t>(s)] = 1;
  }
  return f;
}

}  // namespace

namespace detail {

void segment_codes(const Point* points, std::size_t count, const SegmentationConfig& config, std::int32_t* codes) {
  config.validate();
  const PolarGrid grid(config);
  grid.for_each(points, count, [&](std::size_t i, std::int32_t s) {
    codes[i] = std::isfinite(points[i].z) ? s : kNoSegment;
  });
}

SegmentFeatures features_from_codes(const Point* points, std::size_t count, const std::int32_t* codes,
                                    const FeatureConfig& config) {
  check_inputs(points, count, config);
  std::vector<Accumulator> acc(static_cast<std::size_t>(config.segmentation.num_segments()));
  for (std::size_t i = 0; i < count; ++i)
    if (codes[i] != kNoSegment) add_point(acc[static_cast<std::size_t>(codes[i])], points[i]);
  return finish(acc, config);
}

}  // namespace detail

}  // namespace dsc
