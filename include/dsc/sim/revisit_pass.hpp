#pragma once
// A second, revisit-like pass of a drive: the same path driven again much later, a little to the
// side, with a slightly different heading and (optionally) in the opposite direction over some
// stretches. Rendered in the world of the original pass (SimulatedSequence with a render
// trajectory), it sees the same static world from another viewpoint with other parked cars,
// pedestrians and moving vehicles: what a real revisit looks like, for drives that have none.
//
// Every pose is perturbed in the LiDAR frame of the world (z up; world = first LiDAR frame):
//   lateral offset  d(s) = lateral_amplitude_m * sum_k a_k sin(2 pi s / lambda_k + phi_k) / sum_k a_k,
//                   s = arc length of the LiDAR path (m), K = 3 components with random weights
//                   a_k in [0.5, 1], wavelengths lambda_k uniform in [lateral_wavelength_min_m,
//                   lateral_wavelength_max_m] and phases phi_k: smooth, |d| <= lateral_amplitude_m,
//                   applied along the pose's left axis (perpendicular to its heading, in x-y);
//   yaw jitter      the same construction with yaw_jitter_deg and yaw_wavelength_*_m;
//   reversal        the path is cut into stretches of length uniform in [0.5, 1.5] *
//                   reverse_stretch_m; each is driven with yaw + pi with probability
//                   reverse_fraction (a reverse revisit: the LiDAR looks back along the path);
//   time            times + time_offset_s (the simulator's scene change is keyed on time).
// z, roll and pitch are kept (the simulator uses only x, y and yaw: the sensor rides at the road
// height). Camera poses are Tr * L' * Tr^-1, so ground truth (camera x-z) uses the perturbed
// poses. Everything random is a function of `seed` alone.
#include <cstdint>
#include <string>
#include <vector>

#include "dsc/trajectory.hpp"

namespace dsc::sim {

struct RevisitPassConfig {
  // Road half width is 5.5 +- 1.5 m (WorldConfig): 2.5 m keeps the sensor >= 1.5 m off the kerb.
  double lateral_amplitude_m = 2.5;
  double lateral_wavelength_min_m = 50.0;
  double lateral_wavelength_max_m = 150.0;
  double yaw_jitter_deg = 3.0;
  double yaw_wavelength_min_m = 20.0;
  double yaw_wavelength_max_m = 60.0;
  double time_offset_s = 10000.0;  // > every parked-car period (240 s): all dynamic objects re-drawn
  double reverse_fraction = 0.25;  // share of the stretches driven with yaw + pi (08-like reverse revisits)
  double reverse_stretch_m = 200.0;

  void validate() const;             // throws dsc::Error on a negative / inverted parameter
  std::string describe() const;      // every parameter, for cache keys and logs

  // A twin pass: the very poses of the drive (no lateral offset, no yaw jitter, no reversal),
  // `time_offset_s` later. Only what moves or is parked differs (parked cars, pedestrians and
  // traffic are drawn per time bucket: World::dynamic_boxes), and the sensor noise of frame i is
  // the drive's own. Positives that differ in nothing else.
  static RevisitPassConfig twin(double time_offset_s);
};

// Per-frame perturbation that revisit_pass applies (for tests and plots).
struct RevisitPerturbation {
  std::vector<double> arc;      // arc length of the original LiDAR path at each frame (m)
  std::vector<double> lateral;  // m, + = left of the heading
  std::vector<double> yaw;      // radians added (jitter, + pi on reversed stretches)
  std::vector<std::uint8_t> reversed;
};
RevisitPerturbation revisit_perturbation(const Trajectory& trajectory, const RevisitPassConfig& config,
                                         std::uint64_t seed);

// The revisit pass of `trajectory` (same size, Tr kept, times offset). Needs times.
Trajectory revisit_pass(const Trajectory& trajectory, const RevisitPassConfig& config, std::uint64_t seed);

}  // namespace dsc::sim
