// PointNetVLAD's input: ground removal, sampling to a fixed number of points, scaling.
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "dsc/error.hpp"
#include "dsc/pointnetvlad.hpp"
#include "dsc/splitmix64.hpp"

namespace dsc {

namespace {

bool in_range(const Point& p, const PointNetVladInput& in) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  const float r2 = p.x * p.x + p.y * p.y;
  return r2 <= in.max_range * in.max_range && r2 >= in.min_range * in.min_range;
}

}  // namespace

void PointNetVladInput::validate() const {
  if (num_points < 1 || num_points > (1 << 20)) throw Error("pointnetvlad input: num_points must be in [1, 2^20]");
  if (!(max_range > 0.f && max_range <= 1e4f)) throw Error("pointnetvlad input: max_range must be in (0, 1e4] m");
  if (!(min_range >= 0.f && min_range < max_range)) throw Error("pointnetvlad input: min_range must be in [0, max_range)");
  if (!(ground_cell > 0.f && ground_cell <= max_range)) throw Error("pointnetvlad input: ground_cell must be in (0, max_range]");
  if (!(ground_clearance >= 0.f && ground_clearance <= 100.f))
    throw Error("pointnetvlad input: ground_clearance must be in [0, 100] m");
}

float pointnetvlad_ground_level(const PointCloud& cloud, const PointNetVladInput& in) {
  std::map<std::pair<long, long>, float> lowest;
  for (const Point& p : cloud.points) {
    if (!in_range(p, in)) continue;
    const std::pair<long, long> cell{static_cast<long>(std::floor(p.x / in.ground_cell)),
                                     static_cast<long>(std::floor(p.y / in.ground_cell))};
    auto [it, fresh] = lowest.emplace(cell, p.z);
    if (!fresh) it->second = std::min(it->second, p.z);
  }
  if (lowest.empty()) return 0.f;
  std::vector<float> z;
  z.reserve(lowest.size());
  for (const auto& [cell, v] : lowest) z.push_back(v);
  // The lower median: an element of the set, so that a flat ground gives its exact height.
  const auto mid = z.begin() + static_cast<std::ptrdiff_t>((z.size() - 1) / 2);
  std::nth_element(z.begin(), mid, z.end());
  return *mid;
}

std::vector<float> pointnetvlad_input(const PointCloud& cloud, const PointNetVladInput& in) {
  in.validate();
  const float ground = pointnetvlad_ground_level(cloud, in) + in.ground_clearance;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < cloud.points.size(); ++i)
    if (in_range(cloud.points[i], in) && cloud.points[i].z >= ground) kept.push_back(i);
  const auto N = static_cast<std::size_t>(in.num_points);
  std::vector<float> out(3 * N, 0.f);
  if (kept.empty()) return out;
  SplitMix64 rng(in.seed);
  std::vector<std::size_t> pick;
  pick.reserve(N);
  if (kept.size() >= N) {  // partial Fisher-Yates: N distinct points
    for (std::size_t k = 0; k < N; ++k) {
      std::swap(kept[k], kept[k + rng.below(kept.size() - k)]);
      pick.push_back(kept[k]);
    }
  } else {
    pick = kept;
    while (pick.size() < N) pick.push_back(kept[rng.below(kept.size())]);
  }
  const float s = 1.f / in.max_range;
  for (std::size_t k = 0; k < N; ++k) {
    const Point& p = cloud.points[pick[k]];
    out[3 * k] = p.x * s;
    out[3 * k + 1] = p.y * s;
    out[3 * k + 2] = p.z * s;
  }
  return out;
}

}  // namespace dsc
