#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iterator>
#include <map>
#include <thread>
#include <unordered_map>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/semantic.hpp"
#include "dsc/simulator.hpp"
#include "test_data.hpp"

namespace {

using dsc::sim::SensorConfig;
using dsc::sim::SimulatedSequence;
using dsc::sim::WorldConfig;

// A straight 80 m drive along +x at 8 m/s (LiDAR poses; Tr = identity so camera = LiDAR).
dsc::Trajectory straight(std::size_t n = 100, double step = 0.8) {
  dsc::Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
    P(0, 3) = step * static_cast<double>(i);
    P(1, 3) = 0.02 * static_cast<double>(i);
    t.camera_poses.push_back(P);
    t.times.push_back(0.1 * static_cast<double>(i));
  }
  return t;
}

// Small and quick: 50 m tiles, 2 m terrain, 60 m range, 720 azimuths.
WorldConfig small_world() {
  WorldConfig w;
  w.tile_size = 50.0;
  w.terrain_step = 2.0;
  return w;
}
SensorConfig small_sensor() {
  SensorConfig s = SensorConfig::hdl64e();
  s.azimuth_steps = 720;
  s.max_range = 60.0f;
  return s;
}

bool same_bytes(const dsc::PointCloud& a, const dsc::PointCloud& b) {
  return a.size() == b.size() && std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(dsc::Point)) == 0;
}

// Fraction of a's points with a point of b within tol metres (voxel hash).
double fraction_within(const std::vector<dsc::Point>& a, const std::vector<dsc::Point>& b, float tol) {
  std::unordered_map<std::int64_t, std::vector<dsc::Point>> grid;
  auto key = [&](float x, float y, float z) {
    const auto f = [&](float v) { return static_cast<std::int64_t>(std::floor(v / tol)) & 0x1FFFFF; };
    return (f(x) << 42) | (f(y) << 21) | f(z);
  };
  for (const auto& p : b) grid[key(p.x, p.y, p.z)].push_back(p);
  std::size_t hit = 0;
  for (const auto& p : a) {
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          auto it = grid.find(key(p.x + static_cast<float>(dx) * tol, p.y + static_cast<float>(dy) * tol, p.z + static_cast<float>(dz) * tol));
          if (it == grid.end()) continue;
          for (const auto& q : it->second)
            if (std::hypot(p.x - q.x, p.y - q.y, p.z - q.z) < tol) { found = true; break; }
        }
    hit += found;
  }
  return a.empty() ? 0.0 : static_cast<double>(hit) / static_cast<double>(a.size());
}

}  // namespace

TEST(Sensor, Hdl64ePreset) {
  const SensorConfig s = SensorConfig::hdl64e();
  ASSERT_EQ(s.beams(), 64);
  EXPECT_FLOAT_EQ(s.max_elevation_deg(), 2.0f);
  EXPECT_NEAR(s.min_elevation_deg(), -24.9f, 1e-5);
  EXPECT_NEAR(s.elevations_deg[0] - s.elevations_deg[1], 1.0f / 3.0f, 1e-5);   // upper block
  EXPECT_NEAR(s.elevations_deg[40] - s.elevations_deg[41], 0.5184f, 1e-3);    // lower block
  EXPECT_GE(s.azimuth_steps, 2000);
  EXPECT_FLOAT_EQ(s.mount_height, 1.73f);
  EXPECT_TRUE(s.ego_blocked(-24.9 * M_PI / 180, 0.0));   // bonnet
  EXPECT_FALSE(s.ego_blocked(-10.0 * M_PI / 180, 0.0));
  EXPECT_FALSE(s.ego_blocked(-23.0 * M_PI / 180, M_PI / 2));  // sideways the low beams survive
}

TEST(Sensor, OtherPresetsAreConfigurations) {
  EXPECT_EQ(SensorConfig::preset("VLP-16").beams(), 16);
  EXPECT_FLOAT_EQ(SensorConfig::vlp16().min_elevation_deg(), -15.0f);
  EXPECT_FLOAT_EQ(SensorConfig::vlp16().max_elevation_deg(), 15.0f);
  EXPECT_EQ(SensorConfig::preset("os1-64").beams(), 64);
  EXPECT_EQ(SensorConfig::preset("hdl64e").name, "HDL-64E");
  EXPECT_THROW(SensorConfig::preset("hdl-128"), dsc::Error);
}

TEST(Sensor, RandomizedSensorsSpanTheRangesAndRepeatFromTheSeed) {
  int evenly = 0, fewest = 1000, most = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const SensorConfig s = SensorConfig::randomized(seed);
    ASSERT_GE(s.beams(), 16);
    ASSERT_LE(s.beams(), 128);
    fewest = std::min(fewest, s.beams());
    most = std::max(most, s.beams());
    EXPECT_GE(s.min_elevation_deg(), -25.0f);
    EXPECT_LE(s.min_elevation_deg(), -15.0f + 1e-4f);
    EXPECT_GE(s.max_elevation_deg(), 2.0f - 1e-4f);
    EXPECT_LE(s.max_elevation_deg(), 22.5f);
    EXPECT_TRUE(s.azimuth_steps * s.beams() <= 140000 || s.azimuth_steps == 512) << seed;
    EXPECT_GE(s.mount_height, 1.5f);
    EXPECT_LE(s.mount_height, 2.1f);
    EXPECT_GE(s.dropout, 0.0f);
    EXPECT_LE(s.dropout, 0.08f);
    // Evenly spaced beams have equal gaps.
    const float gap = s.elevations_deg[0] - s.elevations_deg[1];
    bool even = true;
    for (int i = 1; i + 1 < s.beams(); ++i)
      even = even && std::abs((s.elevations_deg[i] - s.elevations_deg[i + 1]) - gap) < 1e-3f;
    evenly += even;
  }
  EXPECT_LE(fewest, 20);
  EXPECT_GE(most, 120);
  EXPECT_GT(evenly, 60);   // about half of the draws
  EXPECT_LT(evenly, 140);
  const SensorConfig a = SensorConfig::randomized(7), b = SensorConfig::preset("random:7");
  EXPECT_EQ(a.elevations_deg, b.elevations_deg);
  EXPECT_EQ(a.azimuth_steps, b.azimuth_steps);
  EXPECT_EQ(a.mount_height, b.mount_height);
  EXPECT_EQ(a.name, "random-7");
  EXPECT_NE(SensorConfig::randomized(8).elevations_deg, a.elevations_deg);
  EXPECT_THROW(SensorConfig::preset("random:"), dsc::Error);
  EXPECT_THROW(SensorConfig::preset("random:7x"), dsc::Error);
}

TEST(RoadNetwork, NearestOnAStraightPath) {
  std::vector<Eigen::Vector3d> pos;
  for (int i = 0; i <= 100; ++i) pos.emplace_back(i, 0.0, 1.73);
  const dsc::sim::RoadNetwork roads(pos, 1.73, 0.5, 25.0);
  const auto q = roads.nearest({30.25, 4.0}, 50.0);
  ASSERT_TRUE(q.found);
  EXPECT_NEAR(q.distance, 4.0, 1e-9);
  EXPECT_NEAR(q.point.x(), 30.25, 1e-9);
  EXPECT_NEAR(q.z, 0.0, 1e-9);
  EXPECT_NEAR(q.tangent.x(), 1.0, 1e-12);
  EXPECT_NEAR(roads.length(), 100.0, 1e-9);
  EXPECT_NEAR(roads.height({50.0, 0.0}), 0.0, 1e-6);
  EXPECT_FALSE(roads.nearest({30.0, 60.0}, 50.0).found);
  Eigen::Vector2d tan;
  EXPECT_NEAR(roads.at_arc(42.5, &tan).x(), 42.5, 1e-9);
}

TEST(World, TileIsAPureFunctionOfItsIndex) {
  const auto traj = straight();
  const dsc::sim::World w(dsc::sim::lidar_positions(traj), small_world(), 7);
  const auto a = w.tile(0, 0);
  (void)w.tile(1, 0);
  (void)w.tile(-1, -1);
  const auto b = w.tile(0, 0);
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  EXPECT_EQ(a.terrain.z, b.terrain.z);
  for (std::size_t i = 0; i < a.boxes.size(); ++i) EXPECT_EQ(a.boxes[i].center, b.boxes[i].center);
  EXPECT_GT(a.boxes.size() + a.spheres.size(), 10u);  // there is a world along the road
  // Terrain matches across tile borders (shared vertex column).
  const auto right = w.tile(1, 0);
  for (int y = 0; y < a.terrain.ny; ++y)
    EXPECT_EQ(a.terrain.z[static_cast<std::size_t>(y * a.terrain.nx + a.terrain.nx - 1)],
              right.terrain.z[static_cast<std::size_t>(y * right.terrain.nx)]);
}

TEST(World, NothingStandsOnTheDrivenPath) {
  const auto traj = straight();
  const auto pos = dsc::sim::lidar_positions(traj);
  const dsc::sim::World w(pos, small_world(), 3);
  for (int ix = -1; ix <= 2; ++ix)
    for (int iy = -1; iy <= 0; ++iy)
      for (const auto& b : w.tile(ix, iy).boxes) {
        const auto q = w.roads().nearest(b.center.head<2>(), 3.0);
        EXPECT_FALSE(q.found && q.distance < 1.0) << "box at " << b.center.transpose();
      }
}

TEST(Simulator, SameSeedSameBytesWhateverWasRenderedBefore) {
  const SimulatedSequence a(straight(), small_world(), small_sensor(), 42);
  const SimulatedSequence b(straight(), small_world(), small_sensor(), 42);
  const dsc::PointCloud fa = a.frame(60);
  (void)b.frame(0);   // b builds other tiles first
  (void)b.frame(99);
  const dsc::PointCloud fb = b.frame(60);
  EXPECT_TRUE(same_bytes(fa, fb));
  EXPECT_TRUE(same_bytes(fa, a.frame(60)));
  const SimulatedSequence c(straight(), small_world(), small_sensor(), 43);
  EXPECT_FALSE(same_bytes(fa, c.frame(60)));
}

// The pose a frame is rendered at: x, y and yaw of the trajectory's LiDAR pose, the height
// (road + sensor height), pitch and roll of the world's road. A pass over the same world whose
// poses are 1.5 m higher, pitched 3 and rolled 2 degrees (as real poses disagree in height and
// tilt) is rendered at the same poses, and its frames show the same scene.
TEST(Simulator, RenderedPoseKeepsXYAndYawTakesTheRoadsHeightAndTilt) {
  const dsc::Trajectory flat = straight(40);
  const SimulatedSequence a(flat, small_world(), small_sensor(), 4);
  dsc::Trajectory tilted = flat;
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  for (auto& P : tilted.camera_poses) {
    P.topLeftCorner<3, 3>() = P.topLeftCorner<3, 3>() * tilt;
    P(2, 3) += 1.5;
  }
  const SimulatedSequence b(a.world_ptr(), tilted, small_sensor(), 4);
  for (std::size_t i : {0u, 17u, 39u}) {
    const Eigen::Matrix4d P = flat.lidar_pose(i), R = a.rendered_lidar_pose(i);
    EXPECT_EQ(R(0, 3), P(0, 3));
    EXPECT_EQ(R(1, 3), P(1, 3));
    EXPECT_DOUBLE_EQ(R(2, 3), a.world().roads().height(P.topRightCorner<2, 1>()) + a.world().config().sensor_height);
    EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), std::atan2(P(1, 0), P(0, 0)), 1e-12);
    EXPECT_TRUE((R.topLeftCorner<3, 3>().isUnitary(1e-12)));
    EXPECT_TRUE(b.rendered_lidar_pose(i).isApprox(R, 1e-12)) << "frame " << i;
    EXPECT_GT(fraction_within(a.frame(i).points, b.frame(i).points, 0.01f), 0.99);
  }
  EXPECT_THROW(a.rendered_lidar_pose(40), dsc::Error);
}

TEST(Simulator, ThreadSafeFrames) {
  const SimulatedSequence seq(straight(), small_world(), small_sensor(), 5);
  std::vector<dsc::PointCloud> par(8), ser(8);
  std::thread t1([&] { for (std::size_t i = 0; i < 8; i += 2) par[i] = seq.frame(10 * i); });
  std::thread t2([&] { for (std::size_t i = 1; i < 8; i += 2) par[i] = seq.frame(10 * i); });
  t1.join();
  t2.join();
  const SimulatedSequence fresh(straight(), small_world(), small_sensor(), 5);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_TRUE(same_bytes(par[i], fresh.frame(10 * i))) << i;
}

TEST(Simulator, SensorFacts) {
  const SensorConfig s = SensorConfig::hdl64e();
  const SimulatedSequence seq(straight(), small_world(), s, 1);
  const auto scan = seq.render(50);
  ASSERT_EQ(scan.ring.size(), scan.cloud.size());
  EXPECT_GT(scan.cloud.size(), 80000u);   // real KITTI: 100-130 k
  EXPECT_LT(scan.cloud.size(), 64u * 2083u);
  std::vector<std::size_t> per_ring(64, 0);
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const auto& p = scan.cloud.points[i];
    const double r = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    ASSERT_LE(r, s.max_range + 0.2);
    ASSERT_GE(r, s.min_range - 0.2);
    const double e = std::atan2(p.z, std::hypot(p.x, p.y)) * 180.0 / M_PI;
    ASSERT_NEAR(e, s.elevations_deg[scan.ring[i]], 0.05);
    ASSERT_GE(p.intensity, 0.f);
    ASSERT_LE(p.intensity, 1.f);
    ++per_ring[scan.ring[i]];
  }
  EXPECT_EQ(per_ring[63], 0u);           // -24.9 deg: hidden by the ego car
  EXPECT_GT(per_ring[40], 1500u);        // mid beams: nearly every ray returns from the ground
  // Nearly no returns below -23 deg (real KITTI: ~1 %).
  const auto st = dsc::sim::scan_stats(scan.cloud, s);
  EXPECT_LT(st.below_cutoff_share, 0.03);
  EXPECT_EQ(st.points, scan.cloud.size());
}

TEST(Simulator, RevisitSharesStaticGeometryButNotDynamicObjects) {
  const SimulatedSequence seq(straight(), small_world(), small_sensor(), 9);
  const Eigen::Matrix4d pose = seq.trajectory().lidar_pose(50);
  const auto a = seq.raycaster().render(pose, 5.0, 1);
  const auto b = seq.raycaster().render(pose, 5000.0, 2);  // much later, other noise
  std::vector<dsc::Point> sa, sb, da, db;
  for (std::size_t i = 0; i < a.cloud.size(); ++i) (a.dynamic[i] ? da : sa).push_back(a.cloud.points[i]);
  for (std::size_t i = 0; i < b.cloud.size(); ++i) (b.dynamic[i] ? db : sb).push_back(b.cloud.points[i]);
  // Static: the same world (within noise), except what the changed cars now hide or reveal.
  EXPECT_GT(fraction_within(sa, sb, 0.08f), 0.9);
  // Dynamic objects changed: the two sets of car / pedestrian points do not coincide.
  ASSERT_FALSE(da.empty() && db.empty());
  EXPECT_LT(fraction_within(da, db, 0.08f), 0.5);
}

TEST(RevisitPass, TwinKeepsEveryPoseAndOnlyShiftsTime) {
  const dsc::sim::RevisitPassConfig c = dsc::sim::RevisitPassConfig::twin(30000.0);
  EXPECT_EQ(c.lateral_amplitude_m, 0.0);
  EXPECT_EQ(c.yaw_jitter_deg, 0.0);
  EXPECT_EQ(c.reverse_fraction, 0.0);
  EXPECT_EQ(c.time_offset_s, 30000.0);
  EXPECT_NO_THROW(c.validate());
  // The offset is in the cache key: twins at other times are other passes.
  EXPECT_NE(c.describe(), dsc::sim::RevisitPassConfig::twin(20000.0).describe());
  const dsc::Trajectory traj = straight(400, 0.9);
  const auto pert = dsc::sim::revisit_perturbation(traj, c, 7);
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ(pert.lateral[i], 0.0) << i;
    EXPECT_EQ(pert.yaw[i], 0.0) << i;
    EXPECT_EQ(pert.reversed[i], 0) << i;
  }
  const dsc::Trajectory pass = dsc::sim::revisit_pass(traj, c, 7);
  ASSERT_EQ(pass.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_TRUE(pass.camera_poses[i].isApprox(traj.camera_poses[i], 1e-12)) << i;
    EXPECT_DOUBLE_EQ(pass.times[i], traj.times[i] + 30000.0) << i;
  }
}

TEST(RevisitPass, TimeOnlyPassSeesTheSameStaticWorld) {
  const dsc::Trajectory traj = straight();
  // A sensor without random loss or noise: a ray that hits static geometry in both passes gives
  // the same point, whatever the dynamic objects did to the noise stream.
  SensorConfig exact = small_sensor();
  exact.range_noise_sigma = 0.0f;
  exact.dropout = 0.0f;
  exact.grazing_dropout = 0.0f;
  exact.range_50 = 1e6f;
  const SimulatedSequence a(traj, small_world(), exact, 9);
  const dsc::Trajectory pass = dsc::sim::revisit_pass(traj, dsc::sim::RevisitPassConfig::twin(10000.0), 4);
  ASSERT_EQ(pass.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_TRUE(pass.camera_poses[i].isApprox(traj.camera_poses[i], 1e-12)) << i;
    EXPECT_DOUBLE_EQ(pass.times[i], traj.times[i] + 10000.0);
  }
  // Built from the original trajectory (a new World) and in the very World of `a`: both render
  // frame i at the perturbed pose and time, and the static points equal a's (same pose, 0.1 mm)
  // except where the re-drawn cars now hide or reveal something.
  const SimulatedSequence b(traj, pass, small_world(), exact, 9, "sim-rev");
  const SimulatedSequence c(a.world_ptr(), pass, exact, 9, "sim-rev");
  EXPECT_EQ(&c.world(), &a.world());
  EXPECT_TRUE(b.trajectory().camera_poses[50].isApprox(pass.camera_poses[50], 0));
  EXPECT_DOUBLE_EQ(b.trajectory().times[50], traj.times[50] + 10000.0);
  std::size_t dynamic_changed = 0;
  for (std::size_t i : {20u, 50u, 80u}) {
    const auto ra = a.render(i), rb = b.render(i), rc = c.render(i);
    EXPECT_TRUE(same_bytes(rb.cloud, rc.cloud)) << i;
    std::vector<dsc::Point> sa, sb, da, db;
    for (std::size_t k = 0; k < ra.cloud.size(); ++k) (ra.dynamic[k] ? da : sa).push_back(ra.cloud.points[k]);
    for (std::size_t k = 0; k < rb.cloud.size(); ++k) (rb.dynamic[k] ? db : sb).push_back(rb.cloud.points[k]);
    // A static point without its twin in the other pass is one that pass's dynamic objects
    // hide: at most as many as that pass has dynamic points (+2 % slack). Frame 20 of this seed: 31994 / 38453 static, 9152 / 2735
    // dynamic points, 98.3 % of a's static points in b, 81.8 % of b's in a.
    const double unmatched_a = (1.0 - fraction_within(sa, sb, 1e-4f)) * static_cast<double>(sa.size());
    const double unmatched_b = (1.0 - fraction_within(sb, sa, 1e-4f)) * static_cast<double>(sb.size());
    EXPECT_LE(unmatched_a, static_cast<double>(db.size()) + 0.02 * static_cast<double>(sa.size())) << i;
    EXPECT_LE(unmatched_b, static_cast<double>(da.size()) + 0.02 * static_cast<double>(sb.size())) << i;
    EXPECT_GT(std::max(sa.size(), sb.size()), 30000u);
    dynamic_changed += fraction_within(da, db, 0.08f) < 0.5 && !(da.empty() && db.empty());
  }
  EXPECT_GE(dynamic_changed, 2u);
  // A sensor at another mount height than the shared world was built for is refused.
  SensorConfig other = exact;
  other.mount_height = 2.0f;
  EXPECT_THROW(SimulatedSequence(a.world_ptr(), pass, other, 9), dsc::Error);
}

TEST(RevisitPass, LateralOffsetYawAndReversalWithinBounds) {
  // 400 m along +x (heading +x: the lateral axis is y).
  dsc::Trajectory traj = straight(500, 0.8);
  for (auto& P : traj.camera_poses) P(1, 3) = 0.0;
  dsc::sim::RevisitPassConfig c;  // defaults: 2.5 m, 3 deg, 25 % reversed stretches of ~200 m
  c.reverse_fraction = 0.0;
  const dsc::Trajectory pass = dsc::sim::revisit_pass(traj, c, 11);
  const auto pert = dsc::sim::revisit_perturbation(traj, c, 11);
  double max_lateral = 0, max_step = 0;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    const Eigen::Matrix4d A = traj.lidar_pose(i), B = pass.lidar_pose(i);
    EXPECT_NEAR(B(0, 3), A(0, 3), 1e-9);   // along the path: unchanged
    EXPECT_NEAR(B(2, 3), A(2, 3), 1e-9);   // z kept
    EXPECT_NEAR(B(1, 3) - A(1, 3), pert.lateral[i], 1e-9);
    EXPECT_LE(std::abs(pert.lateral[i]), c.lateral_amplitude_m + 1e-12);
    const double dyaw = std::atan2(B(1, 0), B(0, 0));
    EXPECT_LE(std::abs(dyaw), 3.0 * M_PI / 180.0 + 1e-12);
    EXPECT_NEAR(dyaw, pert.yaw[i], 1e-9);
    EXPECT_NEAR(pert.arc[i], 0.8 * static_cast<double>(i), 1e-9);
    max_lateral = std::max(max_lateral, std::abs(pert.lateral[i]));
    if (i > 0) max_step = std::max(max_step, std::abs(pert.lateral[i] - pert.lateral[i - 1]));
  }
  EXPECT_GT(max_lateral, 0.5);  // it does move sideways over 400 m
  // Smooth: the slope is at most 2 pi amplitude / shortest wavelength.
  EXPECT_LE(max_step, 2 * M_PI * c.lateral_amplitude_m / c.lateral_wavelength_min_m * 0.8 + 1e-9);
  // Seeded: same seed same poses, another seed other offsets.
  const dsc::Trajectory again = dsc::sim::revisit_pass(traj, c, 11), other = dsc::sim::revisit_pass(traj, c, 12);
  double diff = 0;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_TRUE(again.camera_poses[i] == pass.camera_poses[i]);
    diff = std::max(diff, (other.camera_poses[i] - pass.camera_poses[i]).norm());
  }
  EXPECT_GT(diff, 0.1);
  // Reversal: fraction 1 turns every pose around, 0 none; the position is unaffected by it.
  c.reverse_fraction = 1.0;
  const dsc::Trajectory back = dsc::sim::revisit_pass(traj, c, 11);
  for (std::size_t i = 0; i < traj.size(); i += 50) {
    const Eigen::Matrix4d B = back.lidar_pose(i);
    EXPECT_LT(B(0, 0), -0.99) << i;  // heading -x
    EXPECT_NEAR(B(1, 3), pass.lidar_pose(i)(1, 3), 1e-9);
  }
  c.reverse_fraction = 0.5;
  const auto half = dsc::sim::revisit_perturbation(straight(3000, 0.8), c, 5);
  std::size_t reversed = 0;
  for (auto r : half.reversed) reversed += r;
  EXPECT_GT(reversed, 3000u / 5);  // 2400 m in ~12 stretches of 100..300 m, half reversed
  EXPECT_LT(reversed, 3000u * 4 / 5);
  c.lateral_amplitude_m = -1;
  EXPECT_THROW(dsc::sim::revisit_pass(traj, c, 1), dsc::Error);
}

TEST(RevisitPass, CameraPosesFollowTheLidarWithKittiCalibration) {
  // With KITTI's Tr the ground truth (camera x-z) of the pass is the perturbed LiDAR position
  // seen through Tr: within the lateral bound of the original (plus the camera's lever arm
  // under the few degrees of yaw jitter).
  dsc::Trajectory traj = dsc::sim::make_demo_trajectory();
  dsc::sim::RevisitPassConfig c;
  c.reverse_fraction = 0.0;
  const dsc::Trajectory pass = dsc::sim::revisit_pass(traj, c, 2);
  ASSERT_TRUE(pass.Tr.isApprox(traj.Tr, 0));
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_TRUE(pass.lidar_pose(i).isApprox(pass.Tr.inverse() * pass.camera_poses[i] * pass.Tr, 1e-9));
    EXPECT_LE((pass.ground_xz(i) - traj.ground_xz(i)).norm(), c.lateral_amplitude_m + 0.05) << i;
  }
}

TEST(Simulator, WrittenSequenceReadsBackAsKitti) {
  const SimulatedSequence seq(straight(12), small_world(), small_sensor(), 11, "sim-test");
  const auto dir = dsc::test::temp_dir("sim_write");
  dsc::sim::write_kitti_sequence(seq, 4, 10, dir, 2);
  const dsc::io::KittiSequence back(dir);
  ASSERT_EQ(back.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(same_bytes(back.frame(i), seq.frame(4 + i))) << i;
    EXPECT_EQ(back.frame(i).labels, seq.frame(4 + i).labels) << i;  // labels/%06d.label
    EXPECT_NEAR(back.trajectory().times[i], seq.trajectory().times[4 + i], 1e-9);
  }
  // poses.txt: the rendered poses (as camera-0 poses); poses_kitti.txt: the trajectory's. Exact.
  const Eigen::Matrix4d Tr = seq.trajectory().Tr;
  const auto kitti = dsc::io::read_poses(dir / "poses_kitti.txt");
  ASSERT_EQ(kitti.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(back.trajectory().camera_poses[i], Tr * seq.rendered_lidar_pose(4 + i) * Tr.inverse()) << i;
    EXPECT_EQ(kitti[i], seq.trajectory().camera_poses[4 + i]) << i;
  }
  EXPECT_THROW(dsc::sim::write_kitti_sequence(seq, 5, 13, dir, 1), dsc::Error);
}

TEST(SimulatorLabels, EveryMaterialHasItsSemanticKittiClass) {
  using dsc::sim::Material;
  namespace sem = dsc::semantic;
  const std::pair<Material, std::uint16_t> expected[] = {
      {Material::Road, sem::kRoad},         {Material::Sidewalk, sem::kSidewalk}, {Material::Kerb, sem::kSidewalk},
      {Material::Grass, sem::kTerrain},     {Material::Facade, sem::kBuilding},   {Material::Wall, sem::kBuilding},
      {Material::Fence, sem::kFence},       {Material::Vegetation, sem::kVegetation},
      {Material::Hedge, sem::kVegetation},  {Material::Trunk, sem::kTrunk},       {Material::Metal, sem::kPole},
      {Material::Sign, sem::kTrafficSign},  {Material::Car, sem::kCar},           {Material::Pedestrian, sem::kPerson}};
  EXPECT_EQ(std::size(expected), static_cast<std::size_t>(Material::Count));
  for (const auto& [m, label] : expected) {
    EXPECT_EQ(dsc::sim::semantic_label(m), label) << dsc::sim::material_name(m);
    EXPECT_NE(sem::train_class(label), sem::kIgnored) << dsc::sim::material_name(m);
  }
}

TEST(SimulatorLabels, EveryPointCarriesTheClassOfWhatItsRayHit) {
  namespace sem = dsc::semantic;
  const SimulatedSequence seq(straight(), small_world(), small_sensor(), 5);
  const auto scan = seq.render(50);
  ASSERT_TRUE(scan.cloud.labelled());
  std::map<std::uint16_t, std::size_t> count;
  for (std::size_t k = 0; k < scan.cloud.size(); ++k) {
    const auto& p = scan.cloud.points[k];
    const auto label = scan.cloud.labels[k];
    ASSERT_EQ(label, dsc::sim::semantic_label(scan.material[k])) << k;
    ++count[label];
    // Under the car, within 3 m (nothing is placed there): the road.
    if (std::hypot(p.x, p.y) < 3.0f && p.z < -1.4f) EXPECT_EQ(label, sem::kRoad) << p.x << " " << p.y;
    // Dynamic hits are cars and people, static ones never are.
    EXPECT_EQ(scan.dynamic[k] == 1, label == sem::kCar || label == sem::kPerson) << k;
  }
  EXPECT_GT(count[sem::kRoad], 1000u);
  for (auto c : {sem::kSidewalk, sem::kBuilding, sem::kVegetation, sem::kTrunk}) EXPECT_GT(count[c], 0u) << c;
  EXPECT_EQ(count[sem::kUnlabeled], 0u);
  // The frame source gives the same labels (the same render).
  EXPECT_EQ(seq.frame(50).labels, scan.cloud.labels);
}

TEST(DemoTrajectory, HasARevisitAfterMoreThan30Seconds) {
  const dsc::Trajectory t = dsc::sim::make_demo_trajectory();
  ASSERT_GE(t.size(), 300u);
  ASSERT_LE(t.size(), 600u);
  EXPECT_TRUE(t.camera_poses[0].isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  std::size_t revisits = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t j = i + 1; j < t.size(); ++j)
      if (t.times[j] - t.times[i] > 30.0 && (t.ground_xz(i) - t.ground_xz(j)).norm() < 3.0) ++revisits;
  EXPECT_GT(revisits, 50u);
}

// The validation drive: a seeded random walk over a street grid. Same seed same drive, smooth
// (no jump in position or heading), and it revisits streets the same way, the reverse way and
// across junctions, more than 30 s apart; data/val-city is exactly the seed-1 drive.
TEST(CityTrajectory, SeededSmoothAndRevisitsEveryWay) {
  const dsc::Trajectory t = dsc::sim::make_city_trajectory({}, 1);
  ASSERT_GE(t.size(), 2000u);
  EXPECT_TRUE(t.camera_poses[0].isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  auto yaw = [&](std::size_t i) {  // heading in the camera's x-z ground plane
    const Eigen::Matrix4d& P = t.camera_poses[i];
    return std::atan2(P(0, 2), P(2, 2));
  };
  auto turn = [&](std::size_t i, std::size_t j) {
    return std::abs(std::remainder(yaw(i) - yaw(j), 2 * M_PI)) * 180 / M_PI;
  };
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = (t.ground_xz(i) - t.ground_xz(i - 1)).norm();
    ASSERT_GT(step, 0.5) << i;   // 6.5 .. 9 m/s at 10 Hz
    ASSERT_LT(step, 0.95) << i;
    ASSERT_LT(turn(i, i - 1), 5.0) << i;  // 8 m/s on a 12 m radius: ~3.8 deg a frame
    ASSERT_NEAR(t.times[i] - t.times[i - 1], 0.1, 1e-9);
    ASSERT_NEAR(t.lidar_pose(i)(2, 3), 0.0, 1e-6) << "flat streets";
  }
  std::size_t same = 0, reverse = 0, across = 0;
  for (std::size_t i = 0; i < t.size(); i += 2)
    for (std::size_t j = i + 2; j < t.size(); j += 2)
      if (t.times[j] - t.times[i] > 30.0 && (t.ground_xz(i) - t.ground_xz(j)).norm() < 3.0) {
        const double d = turn(i, j);
        (d < 45 ? same : d > 135 ? reverse : across) += 1;
      }
  EXPECT_GT(same, 500u);
  EXPECT_GT(reverse, 300u);
  EXPECT_GT(across, 10u);

  const dsc::Trajectory again = dsc::sim::make_city_trajectory({}, 1), other = dsc::sim::make_city_trajectory({}, 2);
  ASSERT_EQ(again.size(), t.size());
  for (std::size_t i = 0; i < t.size(); i += 97) EXPECT_TRUE(again.camera_poses[i].isApprox(t.camera_poses[i], 0.0));
  EXPECT_FALSE(other.size() == t.size() && other.camera_poses.back().isApprox(t.camera_poses.back(), 1e-6));

  const auto shipped = dsc::test::source_dir() / "data" / "val-city";
  const dsc::Trajectory file = dsc::io::read_trajectory(shipped);
  ASSERT_EQ(file.size(), t.size()) << shipped << " is `dsc simulate --make-city-trajectory --seed 1`";
  for (std::size_t i = 0; i < t.size(); ++i)
    ASSERT_TRUE(file.camera_poses[i].isApprox(t.camera_poses[i], 1e-6)) << i;

  dsc::sim::CityTrajectoryConfig bad;
  bad.block_min = 20.0;  // shorter than two corner radii
  EXPECT_THROW(dsc::sim::make_city_trajectory(bad, 1), dsc::Error);
}

TEST(Realism, Kitti00HistogramIntersection) {
  DSC_REQUIRE_SHARED_DATA();
  const auto dir = dsc::test::shared_data() / "kitti/sequences/00";
  const SimulatedSequence seq(dsc::io::read_trajectory(dir), {}, SensorConfig::hdl64e(), 1);
  const auto rows = dsc::sim::realism_check(seq, dir, dsc::sim::kitti00_real_frames());
  ASSERT_EQ(rows.size(), 11u);
  double mean = 0;
  for (const auto& r : rows) mean += r.range_intersection / 11.0;
  EXPECT_GE(mean, 0.85);
}
