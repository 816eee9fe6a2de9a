#include "dsc/eval/perturb.hpp"

#include <cmath>

#include "random.hpp"

namespace dsc::eval {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

std::string PerturbConfig::tag() const {
  if (!active()) return "none";
  std::string t;
  if (rotate) t += "rot-";
  if (occlude) t += "occ-";
  t += "s" + std::to_string(seed);
  if (occlude && !wrap_occlusion) t += "-nowrap";
  if (occlude && std::abs(occlusion_width_rad - kPi / 6) > 1e-12) {
    t += "-w" + std::to_string(static_cast<long long>(std::llround(occlusion_width_rad * 1e6)));
  }
  return t;
}

int perturbation_draw(std::uint64_t seed, std::uint64_t frame_index) {
  SplitMix64 rng(splitmix64(seed) ^ splitmix64(frame_index + 0x632be59bd9b4e019ULL));
  return static_cast<int>(rng.below(36001)) - 18000;
}

double perturbation_yaw(const PerturbConfig& config, std::uint64_t frame_index) {
  if (!config.rotate) return 0.0;
  return perturbation_draw(config.seed, frame_index) * kPi / 18000.0;
}

PointCloud perturb(const PointCloud& cloud, const PerturbConfig& config, std::uint64_t frame_index) {
  if (!config.active()) return cloud;
  const double angle = perturbation_draw(config.seed, frame_index) * kPi / 18000.0;
  const double cs = std::cos(angle), sn = std::sin(angle);
  const double lo = angle, hi = angle + config.occlusion_width_rad;
  PointCloud out;
  out.points.reserve(cloud.points.size());
  for (const Point& p : cloud.points) {
    if (config.occlude) {
      const double theta = std::atan2(static_cast<double>(p.y), static_cast<double>(p.x));
      bool inside = theta > lo && theta < hi;
      if (!inside && config.wrap_occlusion) inside = (theta + 2 * kPi) > lo && (theta + 2 * kPi) < hi;
      if (inside) continue;
    }
    Point q = p;
    if (config.rotate) {
      q.x = static_cast<float>(p.x * cs - p.y * sn);
      q.y = static_cast<float>(p.x * sn + p.y * cs);
    }
    out.points.push_back(q);
  }
  return out;
}

}  // namespace dsc::eval
