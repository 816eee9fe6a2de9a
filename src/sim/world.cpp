#include "dsc/sim/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "dsc/error.hpp"
#include "hash.hpp"

namespace dsc::sim {

using detail::hash;
using detail::key;
using detail::u01;

namespace {

constexpr double kPi = 3.14159265358979323846;

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Smooth value noise in [-1, 1] on a unit lattice.
double value_noise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = smoothstep(0, 1, x - fx), ty = smoothstep(0, 1, y - fy);
  auto v = [&](std::int64_t a, std::int64_t b) { return 2.0 * u01(seed, key(a), key(b)) - 1.0; };
  const double a = v(ix, iy) + tx * (v(ix + 1, iy) - v(ix, iy));
  const double b = v(ix, iy + 1) + tx * (v(ix + 1, iy + 1) - v(ix, iy + 1));
  return a + ty * (b - a);
}

std::int64_t floor_div(double v, double cell) { return static_cast<std::int64_t>(std::floor(v / cell)); }

enum ZoneKind { kUrban, kResidential, kGreen, kOpen, kIndustrial, kZoneKinds };

// What a kind of neighbourhood holds (probabilities per lot cell, sizes in metres).
struct ZoneParams {
  double setback_min, setback_max;   // building line behind the sidewalk
  double building;                   // front-row building probability
  double depth_min, depth_max, h_min, h_max;
  double relief;                     // facade relief probability
  double street_trees, poles, parking;
  double hedge, fence, wall;         // front features when there is no building
  double garden_trees, bg_building, bg_trees, lot_parking;
  Material ground;
};

constexpr ZoneParams kZones[kZoneKinds] = {
    // urban: continuous facades close to the street, tall
    {0.0, 2.0, 0.80, 10, 16, 9, 22, 0.7, 0.22, 0.12, 0.60, 0.0, 0.05, 0.05, 0.02, 1.0, 0.05, 0.0,
     Material::Sidewalk},
    // residential: houses behind front gardens, hedges and fences
    {3.0, 8.0, 0.50, 8, 12, 5, 9, 0.2, 0.15, 0.10, 0.50, 0.35, 0.25, 0.0, 0.40, 0.6, 0.25, 0.0,
     Material::Grass},
    // green: parks and tree lines
    {4.0, 15.0, 0.04, 8, 10, 4, 7, 0.0, 0.45, 0.05, 0.15, 0.20, 0.05, 0.0, 0.55, 0.1, 0.55, 0.0,
     Material::Grass},
    // open: fields, parking lots; little structure
    {6.0, 25.0, 0.03, 8, 14, 3, 6, 0.0, 0.04, 0.08, 0.10, 0.0, 0.15, 0.0, 0.05, 0.08, 0.04, 0.25,
     Material::Grass},
    // industrial: long walls, big low halls set back
    {3.0, 12.0, 0.45, 15, 35, 6, 12, 0.1, 0.05, 0.10, 0.30, 0.0, 0.30, 0.35, 0.05, 0.7, 0.05, 0.10,
     Material::Sidewalk},
};

// Salts: one per independent stream of draws.
enum Salt : std::uint64_t {
  kSaltZone = 101, kSaltZoneWarp, kSaltWidth, kSaltTerrain, kSaltLot, kSaltVariant, kSaltCatalogue,
  kSaltTree, kSaltSlot, kSaltPresence, kSaltVehicle, kSaltSetback
};

Eigen::Vector3d at_ground(const Eigen::Vector2d& p, double z) { return {p.x(), p.y(), z}; }

}  // namespace

// ---------------------------------------------------------------------------------------------
// RoadNetwork

RoadNetwork::RoadNetwork(const std::vector<Eigen::Vector3d>& sensor_positions, double sensor_height,
                         double sample_spacing, double gap) {
  for (const auto& s : sensor_positions) {
    const Eigen::Vector3d r(s.x(), s.y(), s.z() - sensor_height);
    if (pts_.empty() || (r.head<2>() - pts_.back().head<2>()).norm() >= sample_spacing) pts_.push_back(r);
  }
  if (!sensor_positions.empty() && pts_.size() >= 1) {
    const auto& s = sensor_positions.back();
    const Eigen::Vector3d r(s.x(), s.y(), s.z() - sensor_height);
    if ((r.head<2>() - pts_.back().head<2>()).norm() > 1e-6) pts_.push_back(r);
  }
  if (pts_.empty()) throw Error("simulator: the trajectory has no poses to build roads from");
  if (pts_.size() == 1) pts_.push_back(pts_[0] + Eigen::Vector3d(0.1, 0, 0));  // standing still

  arc_.assign(pts_.size(), 0.0);
  joined_.assign(pts_.size(), 0);
  for (std::size_t i = 0; i + 1 < pts_.size(); ++i) {
    const double len = (pts_[i + 1].head<2>() - pts_[i].head<2>()).norm();
    joined_[i] = len <= gap ? 1 : 0;
    arc_[i + 1] = arc_[i] + (joined_[i] ? len : 0.0);
  }

  Eigen::Vector2d lo = pts_[0].head<2>(), hi = lo;
  for (const auto& p : pts_) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  gx0_ = floor_div(lo.x(), kCell) - 1;
  gy0_ = floor_div(lo.y(), kCell) - 1;
  gw_ = floor_div(hi.x(), kCell) + 2 - gx0_;
  gh_ = floor_div(hi.y(), kCell) + 2 - gy0_;
  grid_.assign(static_cast<std::size_t>(gw_ * gh_), {});
  for (std::size_t i = 0; i + 1 < pts_.size(); ++i) {
    if (!joined_[i]) continue;
    const Eigen::Vector2d a = pts_[i].head<2>().cwiseMin(pts_[i + 1].head<2>());
    const Eigen::Vector2d b = pts_[i].head<2>().cwiseMax(pts_[i + 1].head<2>());
    for (std::int64_t cy = floor_div(a.y(), kCell); cy <= floor_div(b.y(), kCell); ++cy)
      for (std::int64_t cx = floor_div(a.x(), kCell); cx <= floor_div(b.x(), kCell); ++cx)
        grid_[static_cast<std::size_t>((cy - gy0_) * gw_ + (cx - gx0_))].push_back(static_cast<std::uint32_t>(i));
  }

  // Smoothed height grid: Gaussian splat of the samples, then fill empty cells outwards.
  constexpr double kMargin = 300.0, kSigma = 5.0, kReach = 12.0;
  h0_ = lo - Eigen::Vector2d::Constant(kMargin);
  hw_ = static_cast<int>((hi.x() - lo.x() + 2 * kMargin) / kHeightCell) + 2;
  hh_ = static_cast<int>((hi.y() - lo.y() + 2 * kMargin) / kHeightCell) + 2;
  std::vector<double> sum(static_cast<std::size_t>(hw_ * hh_), 0.0), wsum(sum.size(), 0.0);
  const int reach = static_cast<int>(std::ceil(kReach / kHeightCell));
  for (const auto& p : pts_) {
    const int cx = static_cast<int>(std::lround((p.x() - h0_.x()) / kHeightCell));
    const int cy = static_cast<int>(std::lround((p.y() - h0_.y()) / kHeightCell));
    for (int y = std::max(0, cy - reach); y <= std::min(hh_ - 1, cy + reach); ++y)
      for (int x = std::max(0, cx - reach); x <= std::min(hw_ - 1, cx + reach); ++x) {
        const double d2 = (h0_ + kHeightCell * Eigen::Vector2d(x, y) - p.head<2>()).squaredNorm();
        if (d2 > kReach * kReach) continue;
        const double w = std::exp(-0.5 * d2 / (kSigma * kSigma));
        sum[static_cast<std::size_t>(y * hw_ + x)] += w * p.z();
        wsum[static_cast<std::size_t>(y * hw_ + x)] += w;
      }
  }
  heights_.assign(sum.size(), 0.f);
  std::vector<std::uint8_t> known(sum.size(), 0);
  std::vector<std::size_t> frontier;
  for (std::size_t k = 0; k < sum.size(); ++k)
    if (wsum[k] > 0) {
      heights_[k] = static_cast<float>(sum[k] / wsum[k]);
      known[k] = 1;
      frontier.push_back(k);
    }
  // Breadth-first: every unknown cell takes the mean of its known 4-neighbours.
  while (!frontier.empty()) {
    std::vector<std::size_t> next;
    for (std::size_t k : frontier) {
      const int x = static_cast<int>(k % static_cast<std::size_t>(hw_)), y = static_cast<int>(k / static_cast<std::size_t>(hw_));
      const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[0] >= hw_ || q[1] >= hh_) continue;
        const auto j = static_cast<std::size_t>(q[1] * hw_ + q[0]);
        if (known[j] == 1) continue;
        if (known[j] == 0) next.push_back(j);
        known[j] = 2;  // queued
      }
    }
    for (std::size_t j : next) {
      const int x = static_cast<int>(j % static_cast<std::size_t>(hw_)), y = static_cast<int>(j / static_cast<std::size_t>(hw_));
      double s = 0;
      int c = 0;
      const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[0] >= hw_ || q[1] >= hh_) continue;
        const auto i2 = static_cast<std::size_t>(q[1] * hw_ + q[0]);
        if (known[i2] == 1) { s += heights_[i2]; ++c; }
      }
      heights_[j] = c ? static_cast<float>(s / c) : 0.f;
    }
    for (std::size_t j : next) known[j] = 1;
    frontier = std::move(next);
  }
}

double RoadNetwork::height(const Eigen::Vector2d& p) const {
  const double fx = std::clamp((p.x() - h0_.x()) / kHeightCell, 0.0, hw_ - 1.001);
  const double fy = std::clamp((p.y() - h0_.y()) / kHeightCell, 0.0, hh_ - 1.001);
  const int x = static_cast<int>(fx), y = static_cast<int>(fy);
  const double tx = fx - x, ty = fy - y;
  auto H = [&](int a, int b) { return static_cast<double>(heights_[static_cast<std::size_t>(b * hw_ + a)]); };
  const double a = H(x, y) + tx * (H(x + 1, y) - H(x, y));
  const double b = H(x, y + 1) + tx * (H(x + 1, y + 1) - H(x, y + 1));
  return a + ty * (b - a);
}

RoadNetwork::Nearest RoadNetwork::nearest(const Eigen::Vector2d& p, double max_distance) const {
  Nearest best;
  double best_d2 = max_distance * max_distance;
  const std::int64_t cx = floor_div(p.x(), kCell), cy = floor_div(p.y(), kCell);
  const auto rings = static_cast<std::int64_t>(std::ceil(max_distance / kCell)) + 1;
  auto visit = [&](std::int64_t x, std::int64_t y) {
    if (x < gx0_ || y < gy0_ || x >= gx0_ + gw_ || y >= gy0_ + gh_) return;
    for (std::uint32_t i : grid_[static_cast<std::size_t>((y - gy0_) * gw_ + (x - gx0_))]) {
      const Eigen::Vector2d a = pts_[i].head<2>(), b = pts_[i + 1].head<2>();
      const Eigen::Vector2d ab = b - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector2d q = a + t * ab;
      const double d2 = (p - q).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best.found = true;
        best.point = q;
        best.z = pts_[i].z() + t * (pts_[i + 1].z() - pts_[i].z());
        best.tangent = len2 > 0 ? Eigen::Vector2d(ab / std::sqrt(len2)) : Eigen::Vector2d::UnitX();
        best.arc = arc_[i] + t * (arc_[i + 1] - arc_[i]);
      }
    }
  };
  // Chebyshev rings: cells of ring r + 1 are at least r * kCell away from p.
  for (std::int64_t r = 0; r <= rings; ++r) {
    // Skip rings that lie entirely outside the grid.
    if (cx + r < gx0_ && cy + r < gy0_) continue;
    if (r == 0) {
      visit(cx, cy);
    } else {
      for (std::int64_t x = cx - r; x <= cx + r; ++x) { visit(x, cy - r); visit(x, cy + r); }
      for (std::int64_t y = cy - r + 1; y <= cy + r - 1; ++y) { visit(cx - r, y); visit(cx + r, y); }
    }
    if (best.found && std::sqrt(best_d2) <= static_cast<double>(r) * kCell) break;
  }
  if (best.found) best.distance = std::sqrt(best_d2);
  return best;
}

Eigen::Vector3d RoadNetwork::at_arc(double s, Eigen::Vector2d* tangent) const {
  s = std::clamp(s, 0.0, length());
  auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  std::size_t i = it == arc_.begin() ? 0 : static_cast<std::size_t>(it - arc_.begin()) - 1;
  if (i + 1 >= pts_.size()) i = pts_.size() - 2;
  const double len = arc_[i + 1] - arc_[i];
  const double t = len > 0 ? (s - arc_[i]) / len : 0.0;
  const Eigen::Vector3d d = pts_[i + 1] - pts_[i];
  if (tangent) {
    const double n = d.head<2>().norm();
    *tangent = n > 0 ? Eigen::Vector2d(d.head<2>() / n) : Eigen::Vector2d::UnitX();
  }
  return pts_[i] + t * d;
}

// ---------------------------------------------------------------------------------------------
// World

struct World::Zone {
  int kind = kUrban;
  double setback = 0.0;
};

World::World(const std::vector<Eigen::Vector3d>& sensor_positions, WorldConfig config, std::uint64_t seed)
    : config_(config), seed_(seed),
      roads_(sensor_positions, config.sensor_height, config.path_sample_spacing, config.path_gap) {
  if (config_.tile_size <= 0 || config_.lot_size <= 0 || config_.zone_size <= 0 || config_.terrain_step <= 0)
    throw Error("simulator: tile_size, lot_size, zone_size and terrain_step must be positive");
  if (config_.variety < 1) config_.variety = 1;
}

World::Zone World::zone_at(const Eigen::Vector2d& p) const {
  // Domain warp so zone borders are not axis-aligned squares.
  const double s = config_.zone_size;
  const Eigen::Vector2d q = p + 0.35 * s *
      Eigen::Vector2d(value_noise(hash(seed_, kSaltZoneWarp, 0), p.x() / s, p.y() / s),
                      value_noise(hash(seed_, kSaltZoneWarp, 1), p.x() / s, p.y() / s));
  const std::int64_t zx = floor_div(q.x(), s), zy = floor_div(q.y(), s);
  const double w[kZoneKinds] = {config_.w_urban, config_.w_residential, config_.w_green, config_.w_open,
                                config_.w_industrial};
  double total = 0;
  for (double v : w) total += std::max(0.0, v);
  double u = u01(seed_, kSaltZone, key(zx), key(zy)) * total;
  Zone z;
  z.kind = kZoneKinds - 1;
  for (int k = 0; k < kZoneKinds; ++k) {
    u -= std::max(0.0, w[k]);
    if (u < 0) { z.kind = k; break; }
  }
  const auto& P = kZones[z.kind];
  z.setback = P.setback_min + (P.setback_max - P.setback_min) * u01(seed_, kSaltSetback, key(zx), key(zy));
  return z;
}

double World::road_half_width(const Eigen::Vector2d& p) const {
  return config_.road_half_width +
         config_.road_half_width_jitter * value_noise(hash(seed_, kSaltWidth), p.x() / 80.0, p.y() / 80.0);
}

double World::ground_z(const Eigen::Vector2d& p, const RoadNetwork::Nearest& q) const {
  const double w = q.found ? road_half_width(q.point) : config_.road_half_width;
  double z = roads_.height(p) - config_.road_drop - config_.camber * std::min(q.distance, w);
  if (q.distance > w) z += config_.kerb_height;
  const double edge = w + config_.sidewalk_width;
  if (q.distance > edge) {
    const double L = config_.terrain_wavelength;
    z += config_.terrain_amplitude * value_noise(hash(seed_, kSaltTerrain), p.x() / L, p.y() / L) *
         smoothstep(0.0, 20.0, q.distance - edge);
  }
  return z;
}

double World::ground_z(const Eigen::Vector2d& p) const { return ground_z(p, roads_.nearest(p, 1000.0)); }

std::vector<std::pair<int, int>> World::tiles_near(const Eigen::Vector2d& p, double radius) const {
  const double T = config_.tile_size;
  std::vector<std::pair<int, int>> out;
  const auto x0 = static_cast<int>(std::floor((p.x() - radius) / T));
  const auto x1 = static_cast<int>(std::floor((p.x() + radius) / T));
  const auto y0 = static_cast<int>(std::floor((p.y() - radius) / T));
  const auto y1 = static_cast<int>(std::floor((p.y() + radius) / T));
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      const double dx = std::max({ix * T - p.x(), 0.0, p.x() - (ix + 1) * T});
      const double dy = std::max({iy * T - p.y(), 0.0, p.y() - (iy + 1) * T});
      if (dx * dx + dy * dy <= radius * radius) out.emplace_back(ix, iy);
    }
  return out;
}

TileContent World::tile(int ix, int iy) const {
  TileContent t;
  t.ix = ix;
  t.iy = iy;
  const double T = config_.tile_size;
  t.origin = {ix * T, iy * T};

  // Terrain.
  auto& hf = t.terrain;
  hf.origin = t.origin;
  hf.step = config_.terrain_step;
  hf.nx = static_cast<int>(std::lround(T / hf.step)) + 1;
  hf.ny = hf.nx;
  hf.z.resize(static_cast<std::size_t>(hf.nx * hf.ny));
  for (int y = 0; y < hf.ny; ++y)
    for (int x = 0; x < hf.nx; ++x) {
      const Eigen::Vector2d p = hf.origin + hf.step * Eigen::Vector2d(x, y);
      hf.z[static_cast<std::size_t>(y * hf.nx + x)] = static_cast<float>(ground_z(p));
    }
  hf.cell_material.resize(static_cast<std::size_t>((hf.nx - 1) * (hf.ny - 1)));
  for (int y = 0; y + 1 < hf.ny; ++y)
    for (int x = 0; x + 1 < hf.nx; ++x) {
      const Eigen::Vector2d p = hf.origin + hf.step * Eigen::Vector2d(x + 0.5, y + 0.5);
      const auto q = roads_.nearest(p, 40.0);
      Material m = kZones[zone_at(p).kind].ground;
      if (q.found) {
        const double w = road_half_width(q.point);
        if (q.distance < w) m = Material::Road;
        else if (q.distance < w + config_.sidewalk_width) m = Material::Sidewalk;
      }
      hf.cell_material[static_cast<std::size_t>(y * (hf.nx - 1) + x)] = m;
    }

  // Objects anchored on the lot cells whose centre lies in this tile.
  const double L = config_.lot_size;
  const auto i0 = static_cast<std::int64_t>(std::ceil(ix * T / L - 0.5));
  const auto i1 = static_cast<std::int64_t>(std::ceil((ix + 1) * T / L - 0.5));
  const auto j0 = static_cast<std::int64_t>(std::ceil(iy * T / L - 0.5));
  const auto j1 = static_cast<std::int64_t>(std::ceil((iy + 1) * T / L - 0.5));
  for (std::int64_t j = j0; j < j1; ++j)
    for (std::int64_t i = i0; i < i1; ++i) generate_lot(i, j, &t);
  return t;
}

namespace {

// Helpers that append primitives.
struct Builder {
  const World& world;
  TileContent* tile;
  std::uint64_t seed;

  void box(const Eigen::Vector2d& c, double z_bottom, double z_top, double yaw, double hx, double hy,
           Material m) const {
    Box b;
    b.center = {c.x(), c.y(), 0.5 * (z_bottom + z_top)};
    b.yaw = yaw;
    b.half = Eigen::Vector3f(static_cast<float>(hx), static_cast<float>(hy), static_cast<float>(0.5 * (z_top - z_bottom)));
    b.material = m;
    tile->boxes.push_back(b);
  }

  // A tree: trunk box and a porous crown of small spheres (returns scatter through it).
  void tree(const Eigen::Vector2d& c, std::uint64_t h, double density) const {
    const double g = world.ground_z(c);
    const double trunk = 1.8 + 1.8 * u01(h, 1);
    const double rx = 1.4 + 2.4 * u01(h, 2);
    const double rz = rx * (0.8 + 0.6 * u01(h, 3));
    const double tr = 0.12 + 0.12 * u01(h, 4);
    box(c, g - 0.2, g + trunk + rz, u01(h, 5) * kPi, tr, tr, Material::Trunk);
    const Eigen::Vector3d centre(c.x(), c.y(), g + trunk + rz);
    const int n = std::min(450, static_cast<int>(density * 4.0 / 3.0 * kPi * rx * rx * rz));
    for (int k = 0, tries = 0; k < n && tries < 4 * n; ++tries) {
      const Eigen::Vector3d u(2 * u01(h, 10, tries, 0) - 1, 2 * u01(h, 10, tries, 1) - 1, 2 * u01(h, 10, tries, 2) - 1);
      if (u.squaredNorm() > 1.0) continue;
      Sphere s;
      s.center = centre + Eigen::Vector3d(u.x() * rx, u.y() * rx, u.z() * rz);
      s.radius = static_cast<float>(0.12 + 0.18 * u01(h, 11, tries));
      s.material = Material::Vegetation;
      tile->spheres.push_back(s);
      ++k;
    }
  }
};

}  // namespace

void World::generate_lot(std::int64_t i, std::int64_t j, TileContent* tile) const {
  const double L = config_.lot_size;
  const Eigen::Vector2d c((static_cast<double>(i) + 0.5) * L, (static_cast<double>(j) + 0.5) * L);
  const auto q = roads_.nearest(c, 150.0);
  if (!q.found) return;
  const std::uint64_t cell = hash(seed_, kSaltLot, key(i), key(j));
  auto h = [&](int k) { return u01(cell, k); };
  const Zone zone = zone_at(c);
  const ZoneParams& P = kZones[zone.kind];
  const std::uint64_t variant = hash(seed_, kSaltVariant, key(i), key(j)) % static_cast<std::uint64_t>(config_.variety);
  const std::uint64_t cat = hash(seed_, kSaltCatalogue, static_cast<std::uint64_t>(zone.kind), variant);
  auto v = [&](int k) { return u01(cat, k); };  // catalogue draw: shared by all cells of a variant

  const double d = q.distance;
  const Eigen::Vector2d t = q.tangent;
  Eigen::Vector2d n = d > 1e-6 ? Eigen::Vector2d((c - q.point) / d) : Eigen::Vector2d(-t.y(), t.x());
  const double yaw = std::atan2(t.y(), t.x());
  const double w = road_half_width(q.point);
  const double sw = config_.sidewalk_width;
  const double along = (c - q.point).dot(t);
  const Eigen::Vector2d foot = q.point + along * t;
  auto at = [&](double lateral, double shift) { return Eigen::Vector2d(foot + lateral * n + shift * t); };
  const Builder B{*this, tile, seed_};

  // True when the footprint (centre, yaw, half extents) keeps min_dist from every road.
  auto clear = [&](const Eigen::Vector2d& centre, double byaw, double hx, double hy, double min_dist) {
    const Eigen::Vector2d ax(std::cos(byaw), std::sin(byaw)), ay(-std::sin(byaw), std::cos(byaw));
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy) {
        const Eigen::Vector2d p = centre + sx * hx * ax + sy * hy * ay;
        const auto r = roads_.nearest(p, min_dist);
        if (r.found) return false;
      }
    return true;
  };
  auto slot = [&](DynamicSlot::Kind kind, const Eigen::Vector2d& p, double syaw, int salt) {
    DynamicSlot s;
    s.kind = kind;
    s.center = at_ground(p, ground_z(p));
    s.yaw = syaw;
    s.id = hash(seed_, kSaltSlot, key(i), key(j), static_cast<std::uint64_t>(salt));
    tile->slots.push_back(s);
  };
  const double trees = config_.tree_density;

  if (d < w - 2.2) return;  // the carriageway itself
  if (d < w) {              // parking strip along the kerb
    if (h(10) < P.parking) {
      const Eigen::Vector2d p = at(w - 1.05, 0.0);
      if (clear(p, yaw, 2.5, 0.95, 1.7)) slot(DynamicSlot::Kind::ParkedCar, p, h(11) < 0.5 ? yaw : yaw + kPi, 0);
    }
    return;
  }
  if (d < w + sw) {  // sidewalk: street trees, lamps, signs, pedestrians
    if (h(20) < P.street_trees * trees) {
      B.tree(at(w + 0.8, (h(21) - 0.5) * 2.0), hash(cell, 22), config_.crown_sphere_density);
    } else if (h(23) < P.poles) {
      const Eigen::Vector2d p = at(w + 0.4, 0.0);
      const double g = ground_z(p);
      if (h(24) < 0.6) {  // street lamp with an arm over the road
        const double top = g + 6.0 + 3.0 * v(1);
        B.box(p, g - 0.2, top, yaw, 0.09, 0.09, Material::Metal);
        B.box(p - 0.8 * n, top - 0.15, top, std::atan2(n.y(), n.x()), 0.8, 0.08, Material::Metal);
      } else {            // traffic sign
        const double top = g + 2.2 + 0.8 * v(2);
        B.box(p, g - 0.2, top, yaw, 0.04, 0.04, Material::Metal);
        B.box(p, top, top + 0.6, yaw + 0.5 * kPi * (h(25) < 0.5 ? 1 : 0), 0.3, 0.02, Material::Sign);
      }
    }
    if (h(26) < config_.pedestrian_density)
      slot(DynamicSlot::Kind::Pedestrian, at(w + sw * (0.25 + 0.5 * h(27)), 0.0), yaw, 1);
    return;
  }

  // Building line: the zone's setback, jittered per lot so facades do not form one flat corridor.
  const double front = w + sw + zone.setback + config_.setback_jitter * h(60);
  if (d < front) {  // between sidewalk and building line: occasional tree
    if (h(30) < 0.5 * P.garden_trees * trees) B.tree(c, hash(cell, 31), config_.crown_sphere_density);
    return;
  }
  if (d < front + L) {  // the front row
    if (h(40) < P.building) {
      const double width = L * (1.0 + 0.8 * v(3));
      const double depth = P.depth_min + (P.depth_max - P.depth_min) * v(4);
      const double height = P.h_min + (P.h_max - P.h_min) * v(5) * (0.7 + 0.3 * h(41));
      const Eigen::Vector2d centre = at(front + 0.5 * depth, 0.0);
      if (!clear(centre, yaw, 0.5 * width, 0.5 * depth, w + sw - 0.2)) return;
      const double g = ground_z(centre);
      const Material facade = h(42) < 0.7 ? Material::Facade : Material::Wall;
      B.box(centre, g - 1.0, g + height, yaw, 0.5 * width, 0.5 * depth, facade);
      if (v(6) < 0.4) {  // set-back upper storey
        const Eigen::Vector2d top_c = at(front + 0.5 * depth + 1.5, 0.0);
        B.box(top_c, g + height, g + height + 3.0, yaw, 0.4 * width, 0.5 * depth - 1.5, facade);
      }
      if (h(43) < P.relief) {  // facade relief: pilasters and balcony stacks
        const int cols = std::max(1, static_cast<int>(width / (3.0 + 2.0 * v(7))));
        const double yaw_n = std::atan2(n.y(), n.x());
        for (int k = 0; k < cols; ++k) {
          const double s = -0.5 * width + (k + 0.5) * width / cols;
          if (v(8) < 0.5) {
            B.box(at(front - 0.15, s), g, g + height, yaw_n, 0.15, 0.25, facade);
          } else {
            for (double zf = g + 3.2; zf + 1.2 < g + height; zf += 3.0)
              B.box(at(front - 0.5, s), zf, zf + 1.1, yaw_n, 0.5, 0.9, Material::Wall);
          }
        }
      }
    } else {
      const double u = h(44);
      const Eigen::Vector2d p = at(front - 0.5, 0.0);
      const double g = ground_z(p);
      if (u < P.hedge) {  // hedge in two segments of different height
        for (int k = 0; k < 2; ++k) {
          const double hh = 0.9 + 1.0 * u01(cell, 45, k);
          B.box(at(front - 0.5, (k - 0.5) * 0.5 * L), g - 0.1, g + hh, yaw, 0.25 * L + 0.05, 0.35 + 0.2 * v(9), Material::Hedge);
        }
      } else if (u < P.hedge + P.fence) {  // posts and two rails
        const double fh = 1.0 + 0.8 * v(10);
        for (double s = -0.5 * L; s < 0.5 * L; s += 2.0) B.box(at(front - 0.5, s), g - 0.1, g + fh, yaw, 0.05, 0.05, Material::Fence);
        B.box(p, g + 0.35 * fh, g + 0.35 * fh + 0.08, yaw, 0.5 * L, 0.03, Material::Fence);
        B.box(p, g + 0.9 * fh, g + 0.9 * fh + 0.08, yaw, 0.5 * L, 0.03, Material::Fence);
      } else if (u < P.hedge + P.fence + P.wall) {
        B.box(p, g - 0.2, g + 1.6 + 1.8 * v(11), yaw, 0.5 * L + 0.05, 0.15, Material::Wall);
      }
      if (h(46) < P.garden_trees * trees) B.tree(at(front + 1.0 + 3.0 * h(47), (h(48) - 0.5) * L), hash(cell, 49), config_.crown_sphere_density);
    }
    return;
  }

  // Behind the front row: background buildings, trees, parking lots.
  if (d < front + 30.0 && h(50) < P.lot_parking) {
    const double pyaw = yaw + 0.5 * kPi;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d p = c + (k - 0.5) * 2.6 * t;
      if (clear(p, pyaw, 2.5, 1.0, w + sw)) slot(DynamicSlot::Kind::ParkedCar, p, pyaw, 10 + k);
    }
    return;
  }
  if (h(51) < config_.background_density * P.bg_building) {
    const double width = 8.0 + 20.0 * v(12);
    const double depth = 8.0 + 15.0 * v(13);
    const double height = 4.0 + (P.h_max - 4.0) * v(14);
    const double byaw = yaw + (h(52) - 0.5) * 0.4;
    if (!clear(c, byaw, 0.5 * width, 0.5 * depth, w + sw + 1.0)) return;
    const double g = ground_z(c);
    B.box(c, g - 1.0, g + height, byaw, 0.5 * width, 0.5 * depth, Material::Facade);
    return;
  }
  if (h(53) < P.bg_trees * trees && d < 90.0) {
    const Eigen::Vector2d p = c + L * 0.3 * Eigen::Vector2d(h(54) - 0.5, h(55) - 0.5);
    if (clear(p, 0.0, 0.5, 0.5, w + 0.5)) B.tree(p, hash(cell, 56), config_.crown_sphere_density);
  }
}

void add_car(const Eigen::Vector3d& base, double yaw, double length, double width, double height,
             std::vector<Box>* out) {
  const Eigen::Vector3d ax(std::cos(yaw), std::sin(yaw), 0.0);
  Box body;
  body.center = base + Eigen::Vector3d(0, 0, 0.65);
  body.yaw = yaw;
  body.half = Eigen::Vector3f(static_cast<float>(0.5 * length), static_cast<float>(0.5 * width), 0.35f);
  body.material = Material::Car;
  out->push_back(body);
  Box cabin = body;
  const double ch = std::max(0.2, height - 1.0);
  cabin.center = base - 0.06 * length * ax + Eigen::Vector3d(0, 0, 1.0 + 0.5 * ch);
  cabin.half = Eigen::Vector3f(static_cast<float>(0.28 * length), static_cast<float>(0.46 * width), static_cast<float>(0.5 * ch));
  out->push_back(cabin);
}

void World::dynamic_boxes(const std::vector<DynamicSlot>& slots, double time, const Eigen::Vector2d& p,
                          double radius, double keep_clear, std::vector<Box>* out) const {
  for (const auto& s : slots) {
    const double dist = (s.center.head<2>() - p).norm();
    if (dist > radius) continue;
    const bool car = s.kind == DynamicSlot::Kind::ParkedCar;
    const double period = car ? config_.parked_period_min + (config_.parked_period_max - config_.parked_period_min) *
                                                               u01(seed_, kSaltPresence, s.id, 1)
                              : config_.pedestrian_period;
    const double phase = u01(seed_, kSaltPresence, s.id, 2) * period;
    const auto bucket = static_cast<std::int64_t>(std::floor((time + phase) / period));
    const std::uint64_t b = hash(seed_, kSaltPresence, s.id, key(bucket));
    const double occupancy = car ? config_.parked_occupancy : config_.pedestrian_occupancy;
    if (u01(b, 0) >= occupancy) continue;
    const Eigen::Vector3d ax(std::cos(s.yaw), std::sin(s.yaw), 0.0), ay(-std::sin(s.yaw), std::cos(s.yaw), 0.0);
    if (car) {
      const Eigen::Vector3d c = s.center + (u01(b, 1) - 0.5) * 1.2 * ax;
      if ((c.head<2>() - p).norm() < keep_clear + 2.5) continue;
      add_car(c, s.yaw + (u01(b, 2) - 0.5) * 0.08, 3.9 + 1.0 * u01(b, 3), 1.7 + 0.25 * u01(b, 4),
              1.4 + 0.35 * u01(b, 5), out);
    } else {
      const Eigen::Vector3d c = s.center + (u01(b, 1) - 0.5) * 3.0 * ax + (u01(b, 2) - 0.5) * 1.0 * ay;
      if ((c.head<2>() - p).norm() < keep_clear) continue;
      Box body;
      const float hh = static_cast<float>(0.8 + 0.12 * u01(b, 3));
      body.center = c + Eigen::Vector3d(0, 0, hh);
      body.yaw = u01(b, 4) * kPi;
      body.half = Eigen::Vector3f(0.22f, 0.18f, hh);
      body.material = Material::Pedestrian;
      out->push_back(body);
    }
  }
}

void World::moving_vehicles(const Eigen::Vector2d& p, double radius, double time, double keep_clear,
                            std::vector<Box>* out) const {
  const double L = roads_.length();
  if (config_.moving_vehicle_spacing <= 0 || L < 50.0) return;
  const auto n = static_cast<std::uint64_t>(L / config_.moving_vehicle_spacing);
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::uint64_t h = hash(seed_, kSaltVehicle, k);
    const double speed = 6.0 + 8.0 * u01(h, 1);
    double s = std::fmod(u01(h, 2) * L - speed * time, L);
    if (s < 0) s += L;
    Eigen::Vector2d tan;
    const Eigen::Vector3d on_path = roads_.at_arc(s, &tan);
    const Eigen::Vector2d left(-tan.y(), tan.x());
    const Eigen::Vector2d pos = on_path.head<2>() + config_.moving_vehicle_lateral * left;
    const double dist = (pos - p).norm();
    if (dist > radius || dist < keep_clear + 2.5) continue;
    // Oncoming: heading against the path direction.
    add_car(Eigen::Vector3d(pos.x(), pos.y(), ground_z(pos)), std::atan2(-tan.y(), -tan.x()), 4.0 + 0.9 * u01(h, 3),
            1.75 + 0.2 * u01(h, 4), 1.45 + 0.3 * u01(h, 5), out);
  }
}

}  // namespace dsc::sim
