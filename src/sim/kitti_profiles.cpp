#include "dsc/sim/kitti_profiles.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "hash.hpp"

namespace dsc::sim {

namespace {

// Double-valued knobs by name; `variety` (int) is handled apart.
struct Knob {
  const char* name;
  double WorldConfig::*field;
};
constexpr Knob kKnobs[] = {
    {"w_urban", &WorldConfig::w_urban},
    {"w_residential", &WorldConfig::w_residential},
    {"w_green", &WorldConfig::w_green},
    {"w_open", &WorldConfig::w_open},
    {"w_industrial", &WorldConfig::w_industrial},
    {"setback_jitter", &WorldConfig::setback_jitter},
    {"background_density", &WorldConfig::background_density},
    {"tree_density", &WorldConfig::tree_density},
    {"crown_sphere_density", &WorldConfig::crown_sphere_density},
    {"parked_occupancy", &WorldConfig::parked_occupancy},
    {"parked_period_min", &WorldConfig::parked_period_min},
    {"parked_period_max", &WorldConfig::parked_period_max},
    {"pedestrian_density", &WorldConfig::pedestrian_density},
    {"pedestrian_occupancy", &WorldConfig::pedestrian_occupancy},
    {"pedestrian_period", &WorldConfig::pedestrian_period},
    {"moving_vehicle_spacing", &WorldConfig::moving_vehicle_spacing},
    {"road_half_width", &WorldConfig::road_half_width},
    {"road_half_width_jitter", &WorldConfig::road_half_width_jitter},
    {"zone_size", &WorldConfig::zone_size},
};

const Knob* find_knob(const std::string& name) {
  for (const auto& k : kKnobs)
    if (name == k.name) return &k;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& world_knob_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"variety"};
    for (const auto& k : kKnobs) n.emplace_back(k.name);
    return n;
  }();
  return names;
}

double world_knob(const WorldConfig& config, const std::string& name) {
  if (name == "variety") return config.variety;
  if (const Knob* k = find_knob(name)) return config.*(k->field);
  throw Error("world profile: no knob named '" + name + "'");
}

void set_world_knob(WorldConfig* config, const std::string& name, double value) {
  if (name == "variety") {
    if (value < 1 || value != std::floor(value)) throw Error("world profile: variety must be a positive integer");
    config->variety = static_cast<int>(value);
    return;
  }
  const Knob* k = find_knob(name);
  if (!k) throw Error("world profile: no knob named '" + name + "'");
  config->*(k->field) = value;
}

// Measured with `dsc eval --sim NN --methods sc --stride 2 --no-cache` (neg_100, time rule all,
// sim seed 0); docs/simulator.md has the table and the rounds that led here.
const std::vector<WorldProfile>& kitti_world_profiles() {
  static const std::vector<WorldProfile> profiles = {
      {"02",
       {{"w_urban", 0.45}},
       "More urban zones (weight 0.30 -> 0.45): continuous facades at one setback make look-alike "
       "corridors, i.e. harder negatives. SC F1max 0.880 -> 0.827 (real 0.782)."},
      {"05",
       {{"setback_jitter", 3.0},
        {"variety", 32},
        {"tree_density", 1.5},
        {"w_urban", 0.15},
        {"w_residential", 0.40},
        {"w_open", 0.08}},
       "05's long straight streets between facades at one setback look alike 75-120 m apart: "
       "building lines jittered by up to 3 m per lot, 32 catalogue variants instead of 8, 1.5x "
       "trees, half the urban weight given to residential streets and less open land make places "
       "distinctive. SC F1max 0.618 -> 0.907 (real 0.895; jitter 2 m alone: 0.755, jitter 3 m: "
       "0.819, + variety 32: 0.839)."},
      {"07",
       {{"w_urban", 0.50}, {"setback_jitter", 1.5}},
       "07's one revisit (122 positives after the 30 s rule) was easy in residential/green zones: "
       "more urban zones (0.30 -> 0.50) put look-alike street corridors around it, 1.5 m setback "
       "jitter gives some distinctiveness back. SC F1max 0.900 -> 0.667 (real 0.662; urban 0.50 "
       "alone: 0.576). Depends on which zone covers the revisit, so on the seed: 0.963 / 0.713 "
       "with --sim-seed 1 / 2 (defaults: 0.930 / 0.850)."},
      {"08",
       {{"w_urban", 0.45}},
       "As 02 (within +-0.10 with the defaults, +0.085; this gives margin): more urban zones, "
       "harder look-alike negatives. SC F1max 0.692 -> 0.658 (real 0.607; urban 0.40: 0.667, "
       "0.50: 0.654)."},
  };
  return profiles;
}

WorldConfig apply_world_profile(const WorldProfile& profile) {
  WorldConfig c;
  for (const auto& [name, value] : profile.changes) set_world_knob(&c, name, value);
  return c;
}

std::string world_profile_summary(const WorldProfile& profile) {
  std::string s;
  char buf[64];
  for (const auto& [name, value] : profile.changes) {
    std::snprintf(buf, sizeof buf, "%g", value);
    s += (s.empty() ? "" : ",") + name + "=" + buf;
  }
  return s;
}

WorldProfile kitti_profile_of(const std::string& sequence) {
  for (const auto& p : kitti_world_profiles())
    if (p.sequence == sequence) return p;
  WorldProfile none;
  none.sequence = sequence;
  return none;
}

WorldConfig kitti_world_profile(const std::string& sequence) {
  return apply_world_profile(kitti_profile_of(sequence));
}

std::string kitti_world_profile_summary(const std::string& sequence) {
  return world_profile_summary(kitti_profile_of(sequence));
}

WorldProfile randomized_world_profile(std::uint64_t seed, const std::string& sequence) {
  const std::uint64_t name_hash = fnv1a(sequence);
  constexpr std::uint64_t kSalt = 0x52414E44574C44ull;  // "RANDWLD"
  std::uint64_t draw = 0;
  // Each knob its own draw (index), so adding a knob at the end changes none of the others.
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * detail::u01(seed, kSalt, name_hash, draw++); };
  // Rounded to 3 significant digits: the summary ("%g") then names exactly the world built.
  auto round3 = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return std::strtod(buf, nullptr);
  };
  WorldProfile p;
  p.sequence = sequence;
  const double variety_draw = uniform(0.0, 3.0);
  p.changes.emplace_back("variety", variety_draw < 1.0 ? 8.0 : variety_draw < 2.0 ? 16.0 : 32.0);
  p.changes.emplace_back("setback_jitter", round3(uniform(0.0, 3.0)));
  p.changes.emplace_back("tree_density", round3(uniform(0.7, 1.5)));
  p.changes.emplace_back("w_urban", round3(uniform(0.15, 0.5)));
  p.changes.emplace_back("w_residential", round3(uniform(0.2, 0.4)));
  p.changes.emplace_back("w_open", round3(uniform(0.08, 0.15)));
  p.changes.emplace_back("parked_occupancy", round3(uniform(0.4, 0.8)));
  p.changes.emplace_back("moving_vehicle_spacing", round3(uniform(40.0, 100.0)));
  p.why = "domain randomisation of a training world (seed " + std::to_string(seed) + ")";
  return p;
}

}  // namespace dsc::sim
