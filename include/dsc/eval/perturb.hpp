#pragma once
// The robustness perturbations of the DSC/SSC evaluation (SSC `getLCloud`), seeded per frame so
// that every method sees the same perturbed scan of frame i:
//   rotate : yaw = v / 100 degrees, v a uniform integer in [-18000, 18000]; x' = x c - y s,
//            y' = x s + y c (about the sensor z axis)
//   occlude: drop the points whose azimuth atan2(y, x) of the unrotated point lies in
//            (theta, theta + pi/6), theta = v pi / 18000 (SSC uses the same draw for both)
//   labels : segmentation errors on labelled scans (PointCloud::labels; unlabelled scans are left
//            alone): each point of a class in confusion_partner() takes its partner class with
//            probability label_confusion, then each point takes a uniformly drawn other one of
//            the 19 SemanticKITTI evaluation classes with probability label_noise.
#include <cstdint>
#include <string>

#include "dsc/point_cloud.hpp"

namespace dsc::eval {

struct PerturbConfig {
  bool rotate = false;
  bool occlude = false;
  std::uint64_t seed = 0;
  double occlusion_width_rad = 0.52359877559829887;  // pi / 6 (30 degrees: paper, SSC)
  // SSC compares atan2 in (-pi, pi] with (theta, theta + pi/6) without wrapping, so for
  // theta > 5 pi / 6 it removes less than 30 degrees. true: always remove the full width.
  bool wrap_occlusion = true;
  double label_noise = 0.0;      // fraction of points given a random other class
  double label_confusion = 0.0;  // fraction of points of a confusable class given its partner

  bool noisy_labels() const { return label_noise > 0 || label_confusion > 0; }
  bool active() const { return rotate || occlude || noisy_labels(); }
  // Cache / file tag: "none", "rot-s<seed>", "occ-s<seed>", "rot-occ-s<seed>" (+ "-nowrap");
  // noisy labels add "lab-n<label_noise>-c<label_confusion>-" before the seed ("lab-n0.1-c0.2-s0").
  std::string tag() const;
};

// The class a segmentation network most often gives a point of raw class `raw` instead
// (road <-> sidewalk, parking -> road, building <-> fence, vegetation <-> terrain, trunk ->
// vegetation, pole -> trunk, traffic-sign -> pole, other-ground -> terrain); 0 where none.
std::uint16_t confusion_partner(std::uint16_t raw);

// The per-frame draw v in [-18000, 18000] (SplitMix64 of seed and frame index).
int perturbation_draw(std::uint64_t seed, std::uint64_t frame_index);
// Yaw (radians) applied to frame `frame_index` (0 when !config.rotate).
double perturbation_yaw(const PerturbConfig& config, std::uint64_t frame_index);

PointCloud perturb(const PointCloud& cloud, const PerturbConfig& config, std::uint64_t frame_index);

}  // namespace dsc::eval
