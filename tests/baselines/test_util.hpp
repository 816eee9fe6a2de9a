#pragma once
// Helpers of the baselines tests: real scans of ../shared/data and rigid perturbations.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "dsc/io.hpp"
#include "dsc/point_cloud.hpp"
#include "test_clouds.hpp"
#include "test_data.hpp"

namespace dsc::test {

// The points whose azimuth (atan2(y, x) in [0, 360) degrees) lies in [from, to) removed.
inline PointCloud without_azimuths(const PointCloud& in, double from_deg, double to_deg) {
  PointCloud out;
  for (const auto& p : in.points) {
    double az = std::atan2(double(p.y), double(p.x)) * 180.0 / M_PI;
    if (az < 0) az += 360.0;
    if (az >= from_deg && az < to_deg) continue;
    out.points.push_back(p);
  }
  return out;
}

// One point at the centre of a random 60 % of the bins of a rings x sectors polar grid, random
// heights and intensities (seeded): rotations by whole sectors keep every point far from a bin
// edge, so images are exactly column-permuted.
inline PointCloud bin_centre_cloud(unsigned seed, int rings = 20, int sectors = 60, double max_r = 80.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> z(-2.5, 3.0), intensity(0.0, 1.0);
  std::bernoulli_distribution keep(0.6);
  PointCloud c;
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      if (!keep(rng)) continue;
      const double range = (r + 0.5) * max_r / rings, az = (s + 0.5) * 2 * M_PI / sectors;
      c.points.push_back({float(range * std::cos(az)), float(range * std::sin(az)), float(z(rng)),
                          float(intensity(rng))});
    }
  return c;
}

}  // namespace dsc::test
