#include "dsc/eval/perturb.hpp"

#include <cmath>
#include <cstdio>

#include "dsc/semantic.hpp"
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
  if (noisy_labels()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "lab-n%g-c%g-", label_noise, label_confusion);
    t += buf;
  }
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

std::uint16_t confusion_partner(std::uint16_t raw) {
  using namespace dsc::semantic;
  switch (raw) {
    case kRoad: return kSidewalk;
    case kSidewalk: return kRoad;
    case kParking: return kRoad;
    case kOtherGround: return kTerrain;
    case kBuilding: return kFence;
    case kFence: return kBuilding;
    case kVegetation: return kTerrain;
    case kTerrain: return kVegetation;
    case kTrunk: return kVegetation;
    case kPole: return kTrunk;
    case kTrafficSign: return kPole;
    default: return kUnlabeled;
  }
}

namespace {

void add_label_noise(PointCloud& cloud, const PerturbConfig& config, std::uint64_t frame_index) {
  if (!cloud.labelled()) return;
  SplitMix64 rng(splitmix64(config.seed ^ 0x5bd1e9955bd1e995ULL) ^ splitmix64(frame_index + 0x2545f4914f6cdd1dULL));
  for (std::uint16_t& label : cloud.labels) {
    if (config.label_confusion > 0) {
      const std::uint16_t partner = confusion_partner(label);
      if (rng.uniform() < config.label_confusion && partner != semantic::kUnlabeled) label = partner;
    }
    if (config.label_noise > 0 && rng.uniform() < config.label_noise) {
      // One of the 18 evaluation classes other than the point's own (1..19).
      const std::uint8_t own = semantic::train_class(label);
      std::uint8_t c = static_cast<std::uint8_t>(1 + rng.below(own == semantic::kIgnored ? 19 : 18));
      if (own != semantic::kIgnored && c >= own) ++c;
      label = semantic::raw_class(c);
    }
  }
}

}  // namespace

PointCloud perturb(const PointCloud& cloud, const PerturbConfig& config, std::uint64_t frame_index) {
  if (!config.active()) return cloud;
  if (!config.rotate && !config.occlude) {
    PointCloud out = cloud;
    add_label_noise(out, config, frame_index);
    return out;
  }
  const bool labelled = cloud.labelled();
  const double angle = perturbation_draw(config.seed, frame_index) * kPi / 18000.0;
  const double cs = std::cos(angle), sn = std::sin(angle);
  const double lo = angle, hi = angle + config.occlusion_width_rad;
  PointCloud out;
  out.points.reserve(cloud.points.size());
  if (labelled) out.labels.reserve(cloud.labels.size());
  for (std::size_t k = 0; k < cloud.points.size(); ++k) {
    const Point& p = cloud.points[k];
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
    if (labelled) out.labels.push_back(cloud.labels[k]);
  }
  add_label_noise(out, config, frame_index);
  return out;
}

}  // namespace dsc::eval
