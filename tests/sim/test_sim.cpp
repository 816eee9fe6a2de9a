#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>
#include <unordered_map>

#include "dsc/error.hpp"
#include "dsc/io.hpp"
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

TEST(Simulator, WrittenSequenceReadsBackAsKitti) {
  const SimulatedSequence seq(straight(12), small_world(), small_sensor(), 11, "sim-test");
  const auto dir = dsc::test::temp_dir("sim_write");
  dsc::sim::write_kitti_sequence(seq, 4, 10, dir, 2);
  const dsc::io::KittiSequence back(dir);
  ASSERT_EQ(back.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_TRUE(same_bytes(back.frame(i), seq.frame(4 + i))) << i;
    EXPECT_TRUE(back.trajectory().camera_poses[i].isApprox(seq.trajectory().camera_poses[4 + i], 1e-9));
    EXPECT_NEAR(back.trajectory().times[i], seq.trajectory().times[4 + i], 1e-9);
  }
  EXPECT_THROW(dsc::sim::write_kitti_sequence(seq, 5, 13, dir, 1), dsc::Error);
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
