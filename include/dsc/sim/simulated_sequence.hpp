#pragma once
// A FrameSource that renders every frame on the fly: Trajectory + WorldConfig + SensorConfig +
// seed. The world (roads) is built from all LiDAR poses of the trajectory; frame(i) renders the
// scan at lidar_pose(i) at times[i]. Thread-safe; nothing is ever written to disk.
//
// The world may be built from one trajectory and rendered along another (a second pass of the
// same drive, see revisit_pass.hpp): the static world is a function of (seed, location, road
// network), so a render trajectory over the same roads sees exactly the world of the original
// pass; dynamic objects are keyed on the render times. The sensor noise of frame i is keyed on
// (seed, i) whatever the trajectory.
#include <cstdint>
#include <memory>
#include <string>

#include "dsc/frame_source.hpp"
#include "dsc/sim/raycaster.hpp"
#include "dsc/sim/sensor.hpp"
#include "dsc/sim/world.hpp"

namespace dsc::sim {

class SimulatedSequence : public FrameSource {
 public:
  SimulatedSequence(Trajectory trajectory, WorldConfig world, SensorConfig sensor, std::uint64_t seed,
                    std::string name = "sim");
  // World (road network) from `world_trajectory`, frames at the poses / times of
  // `render_trajectory` (which trajectory() returns). Only x, y and yaw of a render pose are used:
  // the sensor rides at the road height of the world.
  SimulatedSequence(const Trajectory& world_trajectory, Trajectory render_trajectory, WorldConfig world,
                    SensorConfig sensor, std::uint64_t seed, std::string name = "sim");
  // Renders `render_trajectory` in an existing world (shared, not copied: e.g. another pass in
  // the world of `other.world_ptr()`, whatever WorldConfig that world was built with).
  SimulatedSequence(std::shared_ptr<const World> world, Trajectory render_trajectory, SensorConfig sensor,
                    std::uint64_t seed, std::string name = "sim");

  std::string name() const override { return name_; }
  std::size_t size() const override { return trajectory_.size(); }
  PointCloud frame(std::size_t i) const override { return render(i).cloud; }
  const Trajectory& trajectory() const override { return trajectory_; }

  // Frame i with per-point ring / material / dynamic labels.
  RenderedScan render(std::size_t i) const;
  // The noise seed of frame i (a hash of the sequence seed and i).
  std::uint64_t noise_seed(std::size_t i) const;
  // The LiDAR pose frame i is rendered at (world = first LiDAR frame, as Trajectory::lidar_pose):
  // x, y and yaw of the trajectory's, height, pitch and roll of the world's road
  // (Raycaster::sensor_pose). The ground truth of what the scans show.
  Eigen::Matrix4d rendered_lidar_pose(std::size_t i) const;

  const World& world() const noexcept { return *world_; }
  const std::shared_ptr<const World>& world_ptr() const noexcept { return world_; }
  const Raycaster& raycaster() const noexcept { return *raycaster_; }
  std::uint64_t seed() const noexcept { return seed_; }

 private:
  Trajectory trajectory_;
  std::uint64_t seed_;
  std::string name_;
  std::shared_ptr<const World> world_;
  std::unique_ptr<Raycaster> raycaster_;
};

// LiDAR origins of every frame (world = first LiDAR frame), what the road network is built from.
std::vector<Eigen::Vector3d> lidar_positions(const Trajectory& trajectory);

}  // namespace dsc::sim

#include <filesystem>

#include "dsc/progress.hpp"

namespace dsc::sim {

// Renders frames [first, last) of `seq` with `threads` worker threads and writes them in the
// KITTI layout: DIR/velodyne/%06d.bin (renumbered from 0), DIR/labels/%06d.label (SemanticKITTI
// class of every point, instance 0), DIR/poses.txt, DIR/poses_kitti.txt, DIR/times.txt,
// DIR/calib.txt of those frames, so every tool reads the folder like real KITTI. poses.txt holds
// the poses the scans were rendered at (rendered_lidar_pose as camera-0 poses, Tr L Tr^-1: what
// the scans show), poses_kitti.txt the trajectory's own camera-0 poses. Every file is written
// atomically. Returns the number of points written.
std::size_t write_kitti_sequence(const SimulatedSequence& seq, std::size_t first, std::size_t last,
                                 const std::filesystem::path& dir, int threads = 2,
                                 const ProgressFn& progress = {});

}  // namespace dsc::sim
