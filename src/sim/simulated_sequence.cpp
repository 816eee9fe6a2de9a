#include "dsc/sim/simulated_sequence.hpp"

#include "dsc/error.hpp"
#include "hash.hpp"

namespace dsc::sim {

std::vector<Eigen::Vector3d> lidar_positions(const Trajectory& trajectory) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(trajectory.size());
  const Eigen::Matrix4d Tr_inv = trajectory.Tr.inverse();
  for (const auto& P : trajectory.camera_poses) out.push_back((Tr_inv * P * trajectory.Tr).topRightCorner<3, 1>());
  return out;
}

namespace {
void check_render_trajectory(const Trajectory& t) {
  if (t.size() == 0) throw Error("simulator: empty trajectory");
  if (!t.has_times()) throw Error("simulator: the trajectory needs one time per pose");
}
}  // namespace

SimulatedSequence::SimulatedSequence(Trajectory trajectory, WorldConfig world, SensorConfig sensor,
                                     std::uint64_t seed, std::string name)
    : SimulatedSequence(trajectory, trajectory, std::move(world), std::move(sensor), seed, std::move(name)) {}

SimulatedSequence::SimulatedSequence(const Trajectory& world_trajectory, Trajectory render_trajectory,
                                     WorldConfig world, SensorConfig sensor, std::uint64_t seed, std::string name)
    : trajectory_(std::move(render_trajectory)), seed_(seed), name_(std::move(name)) {
  check_render_trajectory(trajectory_);
  if (world_trajectory.size() == 0) throw Error("simulator: empty world trajectory");
  world.sensor_height = sensor.mount_height;
  world_ = std::make_shared<const World>(lidar_positions(world_trajectory), world, seed_);
  raycaster_ = std::make_unique<Raycaster>(world_, std::move(sensor));
}

SimulatedSequence::SimulatedSequence(std::shared_ptr<const World> world, Trajectory render_trajectory,
                                     SensorConfig sensor, std::uint64_t seed, std::string name)
    : trajectory_(std::move(render_trajectory)), seed_(seed), name_(std::move(name)), world_(std::move(world)) {
  check_render_trajectory(trajectory_);
  if (!world_) throw Error("simulator: no world to render in");
  if (world_->config().sensor_height != static_cast<double>(sensor.mount_height))
    throw Error("simulator: the sensor's mount height differs from the world's sensor height");
  raycaster_ = std::make_unique<Raycaster>(world_, std::move(sensor));
}

std::uint64_t SimulatedSequence::noise_seed(std::size_t i) const {
  return detail::hash(seed_, 0x5E4504ull, static_cast<std::uint64_t>(i));
}

Eigen::Matrix4d SimulatedSequence::rendered_lidar_pose(std::size_t i) const {
  if (i >= size()) throw Error("simulator: frame " + std::to_string(i) + " out of range (" + std::to_string(size()) + " frames)");
  return raycaster_->sensor_pose(trajectory_.lidar_pose(i));
}

RenderedScan SimulatedSequence::render(std::size_t i) const {
  if (i >= size()) throw Error("simulator: frame " + std::to_string(i) + " out of range (" + std::to_string(size()) + " frames)");
  return raycaster_->render(trajectory_.lidar_pose(i), trajectory_.times[i], noise_seed(i));
}

}  // namespace dsc::sim

#include <atomic>
#include <cstdio>
#include <exception>
#include <mutex>
#include <thread>

#include "dsc/io.hpp"

namespace dsc::sim {

std::size_t write_kitti_sequence(const SimulatedSequence& seq, std::size_t first, std::size_t last,
                                 const std::filesystem::path& dir, int threads, const ProgressFn& progress) {
  if (first >= last || last > seq.size())
    throw Error("simulate: frame range " + std::to_string(first) + ":" + std::to_string(last) + " is not within 0:" +
                std::to_string(seq.size()));
  std::error_code ec;
  for (const char* sub : {"velodyne", "labels"}) {
    std::filesystem::create_directories(dir / sub, ec);
    if (ec) throw file_error((dir / sub).string(), "cannot create folder: " + ec.message());
  }
  const auto& traj = seq.trajectory();
  // poses.txt: the poses the scans were rendered at, as KITTI camera-0 poses (Tr L Tr^-1), the
  // ground truth of what they show; poses_kitti.txt: the trajectory's own camera-0 poses.
  const Eigen::Matrix4d Tr_inv = traj.Tr.inverse();
  std::vector<Eigen::Matrix4d> rendered;
  rendered.reserve(last - first);
  for (std::size_t i = first; i < last; ++i) rendered.push_back(traj.Tr * seq.rendered_lidar_pose(i) * Tr_inv);
  io::write_poses(dir / "poses.txt", rendered);
  io::write_poses(dir / "poses_kitti.txt", {traj.camera_poses.begin() + static_cast<std::ptrdiff_t>(first),
                                            traj.camera_poses.begin() + static_cast<std::ptrdiff_t>(last)});
  io::write_times(dir / "times.txt", {traj.times.begin() + static_cast<std::ptrdiff_t>(first),
                                      traj.times.begin() + static_cast<std::ptrdiff_t>(last)});
  io::write_calib_tr(dir / "calib.txt", traj.Tr);

  const std::size_t total = last - first;
  std::atomic<std::size_t> next{first}, done{0}, points{0};
  std::mutex mu;
  std::exception_ptr failure;
  auto work = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= last) return;
      try {
        const PointCloud cloud = seq.frame(i);
        char name[32];
        std::snprintf(name, sizeof(name), "%06zu", i - first);
        io::write_kitti_bin(dir / "velodyne" / (std::string(name) + ".bin"), cloud);
        io::write_labels(dir / "labels" / (std::string(name) + ".label"), cloud.labels);
        points += cloud.size();
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        next = last;
        return;
      }
      const std::size_t d = ++done;
      std::lock_guard<std::mutex> lock(mu);
      report(progress, d, total);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < std::max(1, threads); ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return points;
}

}  // namespace dsc::sim
