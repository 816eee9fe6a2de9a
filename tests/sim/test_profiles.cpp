// Per-sequence KITTI world profiles: only the documented knobs change, every other sequence gets
// WorldConfig{} unchanged, knob names round-trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "dsc/error.hpp"
#include "dsc/sim/kitti_profiles.hpp"

namespace {

using namespace dsc::sim;

// The fields no profile may touch (geometry of the world, the sensor mounting), checked apart
// from the knobs.
void expect_structure_unchanged(const WorldConfig& c) {
  const WorldConfig d;
  EXPECT_EQ(c.tile_size, d.tile_size);
  EXPECT_EQ(c.tile_margin, d.tile_margin);
  EXPECT_EQ(c.tile_cache, d.tile_cache);
  EXPECT_EQ(c.lot_size, d.lot_size);
  EXPECT_EQ(c.path_sample_spacing, d.path_sample_spacing);
  EXPECT_EQ(c.path_gap, d.path_gap);
  EXPECT_EQ(c.road_half_width, d.road_half_width);
  EXPECT_EQ(c.sidewalk_width, d.sidewalk_width);
  EXPECT_EQ(c.kerb_height, d.kerb_height);
  EXPECT_EQ(c.road_drop, d.road_drop);
  EXPECT_EQ(c.camber, d.camber);
  EXPECT_EQ(c.terrain_step, d.terrain_step);
  EXPECT_EQ(c.terrain_amplitude, d.terrain_amplitude);
  EXPECT_EQ(c.terrain_wavelength, d.terrain_wavelength);
  EXPECT_EQ(c.moving_vehicle_lateral, d.moving_vehicle_lateral);
  EXPECT_EQ(c.sensor_height, d.sensor_height);
}

TEST(WorldProfiles, SequencesWithoutAProfileGetTheDefaults) {
  const WorldConfig d;
  // Training sequences, the test sequences the defaults fit, and anything else.
  for (const char* nn : {"00", "01", "03", "04", "06", "09", "10", "5", "", "demo"}) {
    const WorldConfig c = kitti_world_profile(nn);
    for (const auto& k : world_knob_names()) EXPECT_EQ(world_knob(c, k), world_knob(d, k)) << nn << " " << k;
    expect_structure_unchanged(c);
    EXPECT_EQ(kitti_world_profile_summary(nn), "") << nn;
  }
}

TEST(WorldProfiles, ProfilesChangeExactlyTheirDocumentedKnobs) {
  const auto& profiles = kitti_world_profiles();
  std::vector<std::string> names;
  for (const auto& p : profiles) names.push_back(p.sequence);
  EXPECT_EQ(names, (std::vector<std::string>{"02", "05", "07", "08"}));
  const WorldConfig d;
  for (const auto& p : profiles) {
    EXPECT_FALSE(p.changes.empty()) << p.sequence;
    EXPECT_FALSE(p.why.empty()) << p.sequence;
    std::map<std::string, double> changed(p.changes.begin(), p.changes.end());
    EXPECT_EQ(changed.size(), p.changes.size()) << p.sequence << ": a knob listed twice";
    const WorldConfig c = kitti_world_profile(p.sequence);
    for (const auto& k : world_knob_names()) {
      const auto it = changed.find(k);
      if (it == changed.end()) {
        EXPECT_EQ(world_knob(c, k), world_knob(d, k)) << p.sequence << " " << k;
      } else {
        EXPECT_EQ(world_knob(c, k), it->second) << p.sequence << " " << k;
        EXPECT_NE(world_knob(c, k), world_knob(d, k)) << p.sequence << " " << k << " 'changed' to its default";
      }
    }
    expect_structure_unchanged(c);
  }
}

TEST(WorldProfiles, CalibratedValues) {
  const WorldConfig c02 = kitti_world_profile("02"), c05 = kitti_world_profile("05"), c07 = kitti_world_profile("07");
  EXPECT_EQ(c02.w_urban, 0.45);
  EXPECT_EQ(c05.setback_jitter, 3.0);
  EXPECT_EQ(c05.variety, 32);
  EXPECT_EQ(c05.tree_density, 1.5);
  EXPECT_EQ(c07.w_urban, 0.50);
  EXPECT_EQ(c07.setback_jitter, 1.5);
  EXPECT_EQ(kitti_world_profile("08").w_urban, 0.45);
  EXPECT_EQ(kitti_world_profile_summary("02"), "w_urban=0.45");
  EXPECT_EQ(kitti_world_profile_summary("07"), "w_urban=0.5,setback_jitter=1.5");
  EXPECT_EQ(kitti_world_profile_summary("05"),
            "setback_jitter=3,variety=32,tree_density=1.5,w_urban=0.15,w_residential=0.4,w_open=0.08");
}

// Domain randomisation: a pure function of (seed, sequence), every knob inside its documented
// range, the summary names exactly the world applied, structure untouched.
TEST(WorldProfiles, RandomizedProfilesStayInTheirRangesAndFollowTheSeed) {
  const std::map<std::string, std::pair<double, double>> range = {
      {"setback_jitter", {0.0, 3.0}},       {"tree_density", {0.7, 1.5}},   {"w_urban", {0.15, 0.5}},
      {"w_residential", {0.2, 0.4}},        {"w_open", {0.08, 0.15}},       {"parked_occupancy", {0.4, 0.8}},
      {"moving_vehicle_spacing", {40, 100}}};
  std::map<double, int> varieties;
  std::map<std::string, double> lowest, highest;
  for (std::uint64_t seed = 0; seed < 40; ++seed)
    for (const char* nn : {"01", "03", "09"}) {
      const WorldProfile p = randomized_world_profile(seed, nn);
      EXPECT_EQ(p.sequence, nn);
      ASSERT_EQ(p.changes.size(), 8u);
      const WorldConfig c = apply_world_profile(p);
      expect_structure_unchanged(c);
      for (const auto& [name, value] : p.changes) {
        EXPECT_EQ(world_knob(c, name), value) << name;
        if (name == "variety") {
          EXPECT_TRUE(value == 8 || value == 16 || value == 32) << value;
          ++varieties[value];
          continue;
        }
        const auto r = range.at(name);
        EXPECT_GE(value, r.first) << name;
        EXPECT_LE(value, r.second) << name;
        lowest[name] = lowest.count(name) ? std::min(lowest[name], value) : value;
        highest[name] = highest.count(name) ? std::max(highest[name], value) : value;
      }
      // The same (seed, sequence) gives the same world; the summary is its exact list.
      const WorldProfile again = randomized_world_profile(seed, nn);
      EXPECT_EQ(world_profile_summary(again), world_profile_summary(p));
      EXPECT_EQ(world_profile_summary(p).rfind("variety=", 0), 0u);
    }
  // 120 draws cover the ranges (not one value stuck) and all three catalogue sizes.
  EXPECT_EQ(varieties.size(), 3u);
  for (const auto& [name, r] : range) EXPECT_GT(highest[name] - lowest[name], 0.6 * (r.second - r.first)) << name;
  // Another seed or another drive is another world.
  EXPECT_NE(world_profile_summary(randomized_world_profile(5, "01")),
            world_profile_summary(randomized_world_profile(6, "01")));
  EXPECT_NE(world_profile_summary(randomized_world_profile(5, "01")),
            world_profile_summary(randomized_world_profile(5, "03")));
}

TEST(WorldProfiles, KnobsByName) {
  WorldConfig c;
  double v = 1.0;
  for (const auto& k : world_knob_names()) {
    v += 1.0;
    set_world_knob(&c, k, v);
    EXPECT_EQ(world_knob(c, k), v) << k;
  }
  EXPECT_EQ(c.variety, 2);
  EXPECT_EQ(c.w_urban, 3.0);
  EXPECT_THROW(set_world_knob(&c, "sensor_height", 2.0), dsc::Error);
  EXPECT_THROW(set_world_knob(&c, "nope", 1.0), dsc::Error);
  EXPECT_THROW(set_world_knob(&c, "variety", 2.5), dsc::Error);
  EXPECT_THROW(set_world_knob(&c, "variety", 0.0), dsc::Error);
  EXPECT_THROW((void)world_knob(c, "nope"), dsc::Error);
}

}  // namespace
