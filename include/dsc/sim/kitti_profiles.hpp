#pragma once
// Per-sequence world profiles for simulating the real KITTI trajectories.
//
// One global WorldConfig cannot give every KITTI test sequence its real difficulty: that follows
// the trajectory's shape (long straight streets in 05, one short loop in 07) as much as the world.
// A profile changes a few difficulty knobs of WorldConfig{} for one sequence so that Scan Context
// on simulated NN lands within +-0.10 F1max of the DSC paper's real value (docs/simulator.md,
// "Difficulty calibration"). Profiles: 02, 05, 07, 08. Every other sequence (the training
// sequences 01, 03, 04, 09, 10 and the test sequences 00, 06) gets WorldConfig{} unchanged.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dsc/sim/world.hpp"

namespace dsc::sim {

struct WorldProfile {
  std::string sequence;                                // "05"
  std::vector<std::pair<std::string, double>> changes;  // WorldConfig field name -> value
  std::string why;                                      // what it changes, the measured effect
};

// All profiles, sorted by sequence.
const std::vector<WorldProfile>& kitti_world_profiles();

// The profile of KITTI sequence `sequence` ("05"), or a profile without changes where there is
// none.
WorldProfile kitti_profile_of(const std::string& sequence);

// The world for KITTI sequence `sequence` ("05"): WorldConfig{} with the sequence's profile
// applied, or WorldConfig{} itself where there is none.
WorldConfig kitti_world_profile(const std::string& sequence);

// "field=value,..." of the sequence's profile ("" without one): names the world in cache ids.
std::string kitti_world_profile_summary(const std::string& sequence);

// Domain randomisation of a training world (`dsc train --randomized-seed`): the knobs the KITTI
// profiles calibrate, each drawn from hash(seed, sequence) over a range that spans the defaults
// and every profile's value, so a network trained in such worlds has seen look-alike urban
// corridors (w_urban up to 0.5), jittered building lines (setback_jitter up to 3 m), many or
// few catalogue variants (variety 8 / 16 / 32), sparse or dense trees and more or less traffic.
// Nothing is drawn from a test trajectory (docs/simulator.md, randomized profiles).
//   variety {8, 16, 32}; setback_jitter [0, 3] m; tree_density [0.7, 1.5];
//   w_urban [0.15, 0.5]; w_residential [0.2, 0.4]; w_open [0.08, 0.15];
//   parked_occupancy [0.4, 0.8]; moving_vehicle_spacing [40, 100] m.
WorldProfile randomized_world_profile(std::uint64_t seed, const std::string& sequence);
// WorldConfig{} with a profile's changes applied, and the profile as "field=value,...".
WorldConfig apply_world_profile(const WorldProfile& profile);
std::string world_profile_summary(const WorldProfile& profile);

// The difficulty knobs a profile may change, by their WorldConfig field name (variety, w_urban,
// setback_jitter, parked_occupancy, ...). set throws dsc::Error for any other name.
const std::vector<std::string>& world_knob_names();
double world_knob(const WorldConfig& config, const std::string& name);
void set_world_knob(WorldConfig* config, const std::string& name, double value);

}  // namespace dsc::sim
