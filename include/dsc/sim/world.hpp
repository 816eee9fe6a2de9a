#pragma once
// The procedural world: a list of primitives (boxes, spheres, a terrain height field) generated
// from a seed and from *location* only, around the road network of a driven trajectory.
//
// Determinism: every object is anchored on one cell of a fixed world grid and is generated from
// hash(seed, cell) plus the road network (built once from all poses of the trajectory). A tile
// holds exactly the objects anchored in it, so the content near a pose never depends on which
// tiles were generated before, nor on frame index or visit order. Dynamic objects (parked cars,
// pedestrians, moving vehicles) depend on (location, time) only.
//
// This header is pure description: no ray casting, no sensor (see raycaster.hpp, sensor.hpp).
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "dsc/sim/sensor.hpp"

namespace dsc::sim {

// An upright box: centre (world, metres), rotation about z, half extents.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  Eigen::Vector3f half = Eigen::Vector3f::Ones();
  Material material = Material::Wall;
};

struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  float radius = 0.2f;
  Material material = Material::Vegetation;
};

// Terrain of one tile: (nx x ny) vertices every `step` metres from `origin`; two triangles a cell,
// material per cell.
struct HeightField {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double step = 1.0;
  int nx = 0;
  int ny = 0;
  std::vector<float> z;               // nx * ny, row-major (y rows)
  std::vector<Material> cell_material;  // (nx-1) * (ny-1)
};

// A place where a car may stand (presence varies with time) or a pedestrian may walk.
struct DynamicSlot {
  enum class Kind : std::uint8_t { ParkedCar, Pedestrian };
  Kind kind = Kind::ParkedCar;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // on the ground
  double yaw = 0.0;
  std::uint64_t id = 0;  // hash of the anchoring cell: decides presence per time bucket
};

// Everything anchored in one tile.
struct TileContent {
  int ix = 0;
  int iy = 0;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // (ix, iy) * tile_size
  HeightField terrain;
  std::vector<Box> boxes;
  std::vector<Sphere> spheres;
  std::vector<DynamicSlot> slots;
};

// Knobs of the world. The defaults were tuned so simulated KITTI 00 scans match the real ones
// (docs/simulator.md); the "difficulty" knobs say how they change place recognition.
struct WorldConfig {
  // Tiling (laziness): tiles of tile_size metres are generated on demand, every tile whose
  // rectangle comes within max_range + tile_margin of the sensor is traced.
  double tile_size = 100.0;
  double tile_margin = 10.0;
  std::size_t tile_cache = 48;     // tiles (with their BVH) kept in the LRU cache
  double lot_size = 6.0;           // grid cell an object is anchored on (metres)
  double zone_size = 70.0;         // grid cell that decides the kind of neighbourhood

  // Road network from the driven path (LiDAR positions of all frames).
  double path_sample_spacing = 0.5;  // metres between kept path samples
  double path_gap = 25.0;            // consecutive samples further apart are not joined
  double road_half_width = 5.5;      // metres from the driven path to the kerb ...
  double road_half_width_jitter = 1.5;  // ... +- this, slowly varying with location
  double sidewalk_width = 2.5;
  double kerb_height = 0.12;
  // The road surface under the sensor lies road_drop below (pose z - sensor_height) and falls
  // off sideways with `camber` (m/m): real KITTI 00 ground near the car is at z = -1.79 m median
  // for a nominal 1.73 m mounting.
  double road_drop = 0.03;
  double camber = 0.01;

  // Terrain: ground follows the road height (pose z - sensor height) and rises or falls away from
  // the road by up to terrain_amplitude metres (value noise of terrain_wavelength).
  double terrain_step = 1.0;
  double terrain_amplitude = 1.5;
  double terrain_wavelength = 60.0;

  // Neighbourhood mix (relative weights of the zone kinds).
  double w_urban = 0.30;
  double w_residential = 0.30;
  double w_green = 0.15;
  double w_open = 0.15;
  double w_industrial = 0.10;
  // Catalogue size: object parameters are drawn from `variety` variants per zone, so a small value
  // makes streets look alike (hard negatives), a large one makes every place unique.
  int variety = 8;
  double setback_jitter = 0.0;       // metres added per lot (uniform 0..this) to the zone's setback
  double background_density = 0.22;  // chance a cell behind the front row holds a building
  double tree_density = 1.0;         // multiplies every tree probability
  double crown_sphere_density = 1.1;  // crown spheres per cubic metre (porosity)

  // Scene change between visits.
  double parked_occupancy = 0.55;     // chance a parking slot is occupied in a time bucket
  double parked_period_min = 25.0;    // seconds; each slot re-draws its car every period,
  double parked_period_max = 240.0;   //   period uniform in [min, max], random phase
  double pedestrian_density = 0.25;   // chance a sidewalk cell has a pedestrian slot
  double pedestrian_occupancy = 0.35;
  double pedestrian_period = 15.0;
  double moving_vehicle_spacing = 70.0;  // metres of path per oncoming vehicle
  double moving_vehicle_lateral = 3.0;   // metres left of the path

  double sensor_height = 1.73;  // the path is the sensor; the road is this far below it
};

// The driven path as a polyline with a spatial hash: nearest point, road height, direction.
class RoadNetwork {
 public:
  struct Nearest {
    bool found = false;
    double distance = 1e30;
    double z = 0.0;                  // road height at the nearest point
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    Eigen::Vector2d tangent = Eigen::Vector2d::UnitX();
    double arc = 0.0;                // arc length of the nearest point
  };

  // sensor_positions: LiDAR origins in world coordinates (z up); road height = z - sensor_height.
  RoadNetwork(const std::vector<Eigen::Vector3d>& sensor_positions, double sensor_height,
              double sample_spacing, double gap);

  Nearest nearest(const Eigen::Vector2d& p, double max_distance) const;
  // Road height at p, smoothed over all passes (Gaussian, sigma 5 m, on a 4 m grid, bilinear):
  // ground-truth heights of two passes over the same place can disagree by a metre (KITTI 00
  // frames 198 / 1634: 0.85 m), the world has one ground, so the simulated sensor rides at
  // height(p) + sensor height, not at the pose's z.
  double height(const Eigen::Vector2d& p) const;
  // Point and unit tangent at arc length s (clamped to [0, length()]).
  Eigen::Vector3d at_arc(double s, Eigen::Vector2d* tangent) const;
  double length() const noexcept { return arc_.empty() ? 0.0 : arc_.back(); }
  std::size_t samples() const noexcept { return pts_.size(); }

 private:
  static constexpr double kCell = 10.0;  // metres, the spatial hash of segments
  std::vector<Eigen::Vector3d> pts_;   // road points (x, y, road z)
  std::vector<double> arc_;
  std::vector<std::uint8_t> joined_;   // segment i (pts_[i] -> pts_[i+1]) exists
  // Dense grid over the bounding box of the path (+ margin): segment ids per cell.
  std::int64_t gx0_ = 0, gy0_ = 0, gw_ = 0, gh_ = 0;
  std::vector<std::vector<std::uint32_t>> grid_;
  static constexpr double kHeightCell = 4.0;
  Eigen::Vector2d h0_ = Eigen::Vector2d::Zero();
  int hw_ = 0, hh_ = 0;
  std::vector<float> heights_;
};

class World {
 public:
  World(const std::vector<Eigen::Vector3d>& sensor_positions, WorldConfig config, std::uint64_t seed);

  const WorldConfig& config() const noexcept { return config_; }
  const RoadNetwork& roads() const noexcept { return roads_; }
  std::uint64_t seed() const noexcept { return seed_; }

  // Static content anchored in tile (ix, iy): a pure function of (seed, ix, iy, road network).
  TileContent tile(int ix, int iy) const;
  // Tiles whose rectangle comes within `radius` of p.
  std::vector<std::pair<int, int>> tiles_near(const Eigen::Vector2d& p, double radius) const;

  // Ground height at p (the terrain the height field samples).
  double ground_z(const Eigen::Vector2d& p) const;

  // Time-dependent objects: what stands in the slots at `time`, and the moving vehicles within
  // `radius` of p at `time`. Nothing is placed within `keep_clear` metres of p (the ego car).
  void dynamic_boxes(const std::vector<DynamicSlot>& slots, double time, const Eigen::Vector2d& p,
                     double radius, double keep_clear, std::vector<Box>* out) const;
  void moving_vehicles(const Eigen::Vector2d& p, double radius, double time, double keep_clear,
                       std::vector<Box>* out) const;

 private:
  WorldConfig config_;
  std::uint64_t seed_;
  RoadNetwork roads_;

  struct Zone;
  Zone zone_at(const Eigen::Vector2d& p) const;
  double road_half_width(const Eigen::Vector2d& p) const;
  double ground_z(const Eigen::Vector2d& p, const RoadNetwork::Nearest& q) const;
  void generate_lot(std::int64_t i, std::int64_t j, TileContent* tile) const;
};

// Appends a car (body + cabin) standing on the ground at `base` to out.
void add_car(const Eigen::Vector3d& base, double yaw, double length, double width, double height,
             std::vector<Box>* out);

}  // namespace dsc::sim
