#pragma once
// The sensor model: what becomes of one ray hit. Separate from the ray caster so another
// sensor is only another SensorConfig.
#include <cmath>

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
inline bool sensor_return(const SensorConfig& s, const RayHit& h, Rng& rng, float* range, float* intensity) {
  const float u_drop = rng.uniform(), u_graze = rng.uniform(), u_det = rng.uniform();
  const float noise = rng.normal(), inoise = rng.normal();
  if (h.t < s.min_range || h.t > s.max_range) return false;
  if (u_drop < s.dropout) return false;
  if (h.cos_inc < s.grazing_cos && u_graze < s.grazing_dropout) return false;
  const float refl = material_reflectivity(h.material);
  const float r50 = s.range_50 * std::sqrt(refl / 0.3f);
  const float x = h.t / r50;
  const float p_det = 1.0f / (1.0f + x * x * x * x);
  if (u_det >= p_det) return false;
  *range = h.t + s.range_noise_sigma * noise;
  const float v = refl * (0.35f + 0.65f * h.cos_inc) + s.intensity_noise_sigma * inoise;
  *intensity = v < 0.f ? 0.f : (v > 0.99f ? 0.99f : v);
  return true;
}

}  // namespace dsc::sim::detail
