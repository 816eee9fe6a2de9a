#include "dsc/sim/scan_stats.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dsc::sim {

ScanStats scan_stats(const PointCloud& cloud, const SensorConfig& sensor) {
  return scan_stats(cloud, sensor, -static_cast<double>(sensor.mount_height) + 0.25);
}

ScanStats scan_stats(const PointCloud& cloud, const SensorConfig& sensor, double ground_z_max) {
  ScanStats s;
  s.points = cloud.size();
  const std::size_t nb = sensor.elevations_deg.size();
  s.per_beam.assign(nb, 0);
  // Beams sorted by elevation, boundaries half-way between neighbours.
  std::vector<std::size_t> order(nb);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return sensor.elevations_deg[a] < sensor.elevations_deg[b]; });
  std::vector<double> bounds;  // upper boundary of sorted beam k
  for (std::size_t k = 0; k + 1 < nb; ++k)
    bounds.push_back(0.5 * (sensor.elevations_deg[order[k]] + sensor.elevations_deg[order[k + 1]]));
  constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;
  std::size_t ground = 0, below = 0;
  for (const auto& p : cloud.points) {
    const double xy = std::hypot(p.x, p.y);
    const double r = std::hypot(xy, static_cast<double>(p.z));
    const double e = std::atan2(p.z, xy) * kRad2Deg;
    if (nb > 0) {
      const auto k = static_cast<std::size_t>(std::upper_bound(bounds.begin(), bounds.end(), e) - bounds.begin());
      ++s.per_beam[order[k]];
    }
    std::size_t bin = kRangeBinEdges.size() - 1;
    while (bin > 0 && r < kRangeBinEdges[bin]) --bin;
    s.range_share[bin] += 1.0;
    if (p.z < ground_z_max) ++ground;
    if (e < sensor.ego_min_elevation_deg) ++below;
    s.max_range = std::max(s.max_range, r);
  }
  if (s.points) {
    for (auto& v : s.range_share) v /= static_cast<double>(s.points);
    s.ground_share = static_cast<double>(ground) / static_cast<double>(s.points);
    s.below_cutoff_share = static_cast<double>(below) / static_cast<double>(s.points);
  }
  return s;
}

double histogram_intersection(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::min(a[i], b[i]);
  return s;
}

double histogram_intersection(const std::vector<std::size_t>& a, const std::vector<std::size_t>& b) {
  const double ta = static_cast<double>(std::accumulate(a.begin(), a.end(), std::size_t{0}));
  const double tb = static_cast<double>(std::accumulate(b.begin(), b.end(), std::size_t{0}));
  if (ta <= 0 || tb <= 0 || a.size() != b.size()) return 0.0;
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::min(static_cast<double>(a[i]) / ta, static_cast<double>(b[i]) / tb);
  return s;
}

}  // namespace dsc::sim
