#pragma once
// Per-sequence world profiles for simulating the real KITTI trajectories.
//
// One global WorldConfig cannot give every KITTI test sequence its real difficulty: that follows
// the trajectory's shape (long straight streets in 05, one short loop in 07) as much as the world.
// A profile changes a few difficulty knobs of WorldConfig{} for one sequence so that Scan Context
// on simulated NN lands within +-0.10 F1max of the DSC paper's real value (docs/simulator.md,
// "Difficulty calibration"). Profiles: 02, 05, 07, 08. Every other sequence (the training
// sequences 01, 03, 04, 09, 10 and the test sequences 00, 06) gets WorldConfig{} unchanged.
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

// The world for KITTI sequence `sequence` ("05"): WorldConfig{} with the sequence's profile
// applied, or WorldConfig{} itself where there is none.
WorldConfig kitti_world_profile(const std::string& sequence);

// "field=value,..." of the sequence's profile ("" without one): names the world in cache ids.
std::string kitti_world_profile_summary(const std::string& sequence);

// The difficulty knobs a profile may change, by their WorldConfig field name (variety, w_urban,
// setback_jitter, parked_occupancy, ...). set throws dsc::Error for any other name.
const std::vector<std::string>& world_knob_names();
double world_knob(const WorldConfig& config, const std::string& name);
void set_world_knob(WorldConfig* config, const std::string& name, double value);

}  // namespace dsc::sim
