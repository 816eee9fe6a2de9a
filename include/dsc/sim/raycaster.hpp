#pragma once
// Renders LiDAR scans of a World with Embree 3: one BVH per world tile (built lazily, kept in an
// LRU cache), instanced into a small per-frame scene together with the time-dependent objects.
// Rays are cast in coherent 16-wide packets (16 neighbouring azimuths of one beam); the sensor
// model (noise, dropouts, intensity) then turns hits into points.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "dsc/point_cloud.hpp"
#include "dsc/sim/sensor.hpp"
#include "dsc/sim/world.hpp"

namespace dsc::sim {

// A scan plus what the simulator knows about each point (parallel arrays).
struct RenderedScan {
  PointCloud cloud;                    // sensor frame: x forward, y left, z up
  std::vector<std::uint8_t> ring;      // beam index (position in SensorConfig::elevations_deg)
  std::vector<Material> material;
  std::vector<std::uint8_t> dynamic;   // 1 for parked cars, pedestrians, moving vehicles
};

struct RaycasterStats {
  std::size_t tiles_built = 0;
  std::size_t tile_requests = 0;
  double tile_build_seconds = 0.0;     // generation + BVH build, all tiles
  std::size_t tiles_cached = 0;
};

class Raycaster {
 public:
  Raycaster(std::shared_ptr<const World> world, SensorConfig sensor);
  ~Raycaster();
  Raycaster(const Raycaster&) = delete;
  Raycaster& operator=(const Raycaster&) = delete;

  // One revolution at LiDAR pose `pose` (sensor -> world), at `time` seconds (decides the dynamic
  // objects); noise_seed drives the sensor noise. Thread-safe; the result depends only on the
  // arguments (never on which tiles are cached).
  RenderedScan render(const Eigen::Matrix4d& pose, double time, std::uint64_t noise_seed) const;
  // The pose a scan at `pose` is rendered at: x, y and yaw of `pose`, the height (road height +
  // sensor height) and the pitch and roll of the world's road there.
  Eigen::Matrix4d sensor_pose(const Eigen::Matrix4d& pose) const;

  const SensorConfig& sensor() const noexcept;
  const World& world() const noexcept;
  RaycasterStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsc::sim
