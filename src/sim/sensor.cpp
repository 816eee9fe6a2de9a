#include "dsc/sim/sensor.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "dsc/error.hpp"

namespace dsc::sim {

float SensorConfig::min_elevation_deg() const {
  return elevations_deg.empty() ? 0.f : *std::min_element(elevations_deg.begin(), elevations_deg.end());
}
float SensorConfig::max_elevation_deg() const {
  return elevations_deg.empty() ? 0.f : *std::max_element(elevations_deg.begin(), elevations_deg.end());
}

bool SensorConfig::ego_blocked(double elevation_rad, double azimuth_rad) const {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  const double side = std::pow(std::abs(std::sin(azimuth_rad)), static_cast<double>(ego_profile_exponent));
  const double limit = ego_front_elevation_deg + (ego_side_elevation_deg - ego_front_elevation_deg) * side;
  return elevation_rad * kDeg < limit;
}

SensorConfig SensorConfig::hdl64e() {
  SensorConfig s;
  s.name = "HDL-64E";
  // Upper block: 32 lasers from +2.0 to -8.33 deg (1/3 deg apart); lower block: 32 lasers from
  // -8.83 to -24.9 deg (~0.52 deg apart), as in the HDL-64E S2 manual and KITTI's 26.9 deg FOV.
  for (int i = 0; i < 32; ++i) s.elevations_deg.push_back(2.0f - static_cast<float>(i) / 3.0f);
  for (int i = 0; i < 32; ++i) s.elevations_deg.push_back(-8.83f - static_cast<float>(i) * (24.9f - 8.83f) / 31.0f);
  s.azimuth_steps = 2083;
  s.max_range = 120.0f;
  s.mount_height = 1.73f;
  return s;
}

SensorConfig SensorConfig::vlp16() {
  SensorConfig s;
  s.name = "VLP-16";
  for (int i = 0; i < 16; ++i) s.elevations_deg.push_back(-15.0f + 2.0f * static_cast<float>(i));
  s.azimuth_steps = 1800;
  s.max_range = 100.0f;
  s.range_50 = 60.0f;
  s.range_noise_sigma = 0.03f;
  s.ego_front_elevation_deg = s.ego_side_elevation_deg = -90.0f;  // on a mast: the ego box masks
  s.mount_height = 1.8f;
  return s;
}

SensorConfig SensorConfig::os1_64() {
  SensorConfig s;
  s.name = "OS1-64";
  for (int i = 0; i < 64; ++i) s.elevations_deg.push_back(16.6f - 33.2f * static_cast<float>(i) / 63.0f);
  s.azimuth_steps = 1024;  // the common 1024 x 10 Hz mode
  s.max_range = 120.0f;
  s.range_50 = 55.0f;
  s.range_noise_sigma = 0.03f;
  s.ego_front_elevation_deg = s.ego_side_elevation_deg = -90.0f;
  s.mount_height = 1.8f;
  return s;
}

SensorConfig SensorConfig::preset(const std::string& name) {
  std::string n;
  for (char c : name)
    if (std::isalnum(static_cast<unsigned char>(c))) n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (n == "hdl64e" || n == "hdl64" || n == "kitti") return hdl64e();
  if (n == "vlp16") return vlp16();
  if (n == "os164" || n == "ouster" || n == "os1") return os1_64();
  throw Error("unknown sensor '" + name + "' (known: hdl64e, vlp16, os1-64)");
}

float material_reflectivity(Material m) {
  switch (m) {
    case Material::Road: return 0.18f;
    case Material::Sidewalk: return 0.28f;
    case Material::Grass: return 0.35f;
    case Material::Facade: return 0.40f;
    case Material::Wall: return 0.30f;
    case Material::Vegetation: return 0.45f;
    case Material::Trunk: return 0.30f;
    case Material::Metal: return 0.35f;
    case Material::Sign: return 0.90f;
    case Material::Car: return 0.25f;
    case Material::Pedestrian: return 0.30f;
    case Material::Fence: return 0.30f;
    case Material::Hedge: return 0.40f;
    case Material::Kerb: return 0.30f;
    case Material::Count: break;
  }
  return 0.3f;
}

const char* material_name(Material m) {
  static const char* names[] = {"road", "sidewalk", "grass", "facade", "wall", "vegetation", "trunk",
                                "metal", "sign", "car", "pedestrian", "fence", "hedge", "kerb"};
  const auto i = static_cast<std::size_t>(m);
  return i < sizeof(names) / sizeof(names[0]) ? names[i] : "?";
}

bool material_is_ground(Material m) {
  return m == Material::Road || m == Material::Sidewalk || m == Material::Grass || m == Material::Kerb;
}

}  // namespace dsc::sim
