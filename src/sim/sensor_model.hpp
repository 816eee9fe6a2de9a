#pragma once
// The sensor model: what becomes of one ray hit. Separate from the ray caster so another
// sensor is only another SensorConfig.
#include <array>
#include <cmath>
#include <cstddef>

#include "dsc/sim/sensor.hpp"
#include "hash.hpp"

namespace dsc::sim::detail {

struct RayHit {
  float t = 0.f;        // metres along the unit ray direction
  float cos_inc = 1.f;  // |cos| between ray and surface normal
  Material material = Material::Road;
  bool dynamic = false;
};

// Returns false when no point is reported; else writes the measured range and intensity.
// Draws from rng in a fixed order (so a scan is a pure function of its noise seed).
inline bool sensor_return(const SensorConfig& s, const float* reflectivity, const RayHit& h, Rng& rng, float* range,
                          float* intensity) {
  // Three uniforms from one draw (21 bits each); noise only for returns that survive.
  const std::uint64_t r = rng.next();
  constexpr float k21 = 1.0f / 2097152.0f;
  const float u_drop = static_cast<float>(r & 0x1FFFFF) * k21;
  const float u_graze = static_cast<float>((r >> 21) & 0x1FFFFF) * k21;
  const float u_det = static_cast<float>((r >> 42) & 0x1FFFFF) * k21;
  if (h.t < s.min_range || h.t > s.max_range) return false;
  if (u_drop < s.dropout) return false;
  if (h.cos_inc < s.grazing_cos && u_graze < s.grazing_dropout) return false;
  const float refl = reflectivity[static_cast<std::size_t>(h.material)];
  const float r50 = s.range_50 * std::sqrt(refl / 0.3f);
  const float x = h.t / r50;
  const float x2 = x * x;
  if (u_det * (1.0f + x2 * x2) >= 1.0f) return false;  // detection probability 1 / (1 + x^4)
  *range = h.t + s.range_noise_sigma * rng.normal_fast();
  const float v = refl * (0.35f + 0.65f * h.cos_inc) + s.intensity_noise_sigma * rng.normal_fast();
  *intensity = v < 0.f ? 0.f : (v > 0.99f ? 0.99f : v);
  return true;
}

// Reflectivity of every material, indexed by Material.
inline std::array<float, static_cast<std::size_t>(Material::Count)> reflectivity_table() {
  std::array<float, static_cast<std::size_t>(Material::Count)> t{};
  for (std::size_t m = 0; m < t.size(); ++m) t[m] = material_reflectivity(static_cast<Material>(m));
  return t;
}

}  // namespace dsc::sim::detail
