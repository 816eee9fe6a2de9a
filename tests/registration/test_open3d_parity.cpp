// dsc's registration against Open3D's own calls: the normals are those of Open3D's
// EstimateNormals (k = 15, up to sign, to ~1e-9), and point-to-plane ICP, which runs Open3D's
// RegistrationICP step for step on a k-d tree kept with the prepared match scan and a search
// pruned at the correspondence distance, gives Open3D's pose on the same normals.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>

#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include "dsc/registration.hpp"
#include "synthetic_scene.hpp"
#include "test_clouds.hpp"

namespace {

namespace o3r = open3d::pipelines::registration;

// The prepared scan's points and normals as an Open3D cloud.
open3d::geometry::PointCloud open3d_cloud(const dsc::PreparedScan& s) {
  open3d::geometry::PointCloud pc;
  const Eigen::Matrix3Xd p = s.points(), n = s.normals();
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    pc.points_.push_back(p.col(i));
    pc.normals_.push_back(n.col(i));
  }
  return pc;
}

struct Scans {
  dsc::Scan match, query, other;
};
Scans scans(const dsc::RegistrationConfig& cfg) {
  return {dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(4), Eigen::Matrix4d::Identity()), cfg),
          dsc::prepare_scan(
              dsc::test::scan_from(dsc::test::scene_points(4), dsc::test::pose_xyz_yaw(1.0, -0.6, 0.0, 0.2)), cfg),
          dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(7), Eigen::Matrix4d::Identity()), cfg)};
}

// prepare_scan as Open3D does it: the points within min_range..max_range (x-y), then
// VoxelDownSample, as floats.
dsc::Scan open3d_prepared(const dsc::PointCloud& cloud, const dsc::RegistrationConfig& c) {
  open3d::geometry::PointCloud pc;
  for (const auto& p : cloud.points) {
    const double r = double(p.x) * p.x + double(p.y) * p.y;
    if (r >= c.min_range * c.min_range && r <= c.max_range * c.max_range) pc.points_.emplace_back(p.x, p.y, p.z);
  }
  const auto down = pc.VoxelDownSample(c.voxel_size);
  dsc::Scan s(3, Eigen::Index(down->points_.size()));
  for (std::size_t i = 0; i < down->points_.size(); ++i) s.col(Eigen::Index(i)) = down->points_[i].cast<float>();
  return s;
}

}  // namespace

// prepare_scan's voxel average is Open3D's VoxelDownSample, bit for bit and in its order: on a
// synthetic scan, on the same points shuffled (no two neighbours in one cube), at two voxel
// sizes, and on a real KITTI scan where the shared data is present.
TEST(Open3dParity, ScanPreparationIsOpen3dsVoxelAverage) {
  std::vector<dsc::PointCloud> clouds{dsc::test::scan_from(dsc::test::scene_points(4), Eigen::Matrix4d::Identity())};
  clouds.push_back(clouds[0]);
  std::shuffle(clouds[1].points.begin(), clouds[1].points.end(), std::mt19937(7));
  if (dsc::test::have_shared_data()) clouds.push_back(dsc::test::kitti_scan("00", 0));
  for (std::size_t k = 0; k < clouds.size(); ++k)
    for (const double voxel : {1.0, 0.35}) {
      dsc::RegistrationConfig cfg;
      cfg.voxel_size = voxel;
      const dsc::Scan got = dsc::prepare_scan(clouds[k], cfg), want = open3d_prepared(clouds[k], cfg);
      ASSERT_EQ(got.cols(), want.cols()) << "cloud " << k << " voxel " << voxel;
      ASSERT_GT(got.cols(), 500);
      EXPECT_TRUE(got == want) << "cloud " << k << " voxel " << voxel;
    }
}

TEST(Open3dParity, NormalsAreOpen3dsUpToSign) {
  omp_set_num_threads(1);
  const dsc::RegistrationConfig cfg;
  const auto s = scans(cfg);
  const dsc::PreparedScan p = dsc::prepare_registration(s.match, cfg);
  auto ref = open3d_cloud(p);
  ref.normals_.clear();
  ref.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(cfg.neighbours), true);
  const Eigen::Matrix3Xd n = p.normals();
  ASSERT_EQ(std::size_t(n.cols()), ref.normals_.size());
  ASSERT_GT(n.cols(), 1000);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < n.cols(); ++i) {
    EXPECT_NEAR(n.col(i).norm(), 1.0, 1e-12);
    worst = std::max(worst, 1.0 - std::abs(n.col(i).dot(ref.normals_[std::size_t(i)])));
  }
  EXPECT_LT(worst, 1e-9);
}

// Two scans of two scenes' places (a true pair and a false one), from a pose 1.5 m and 8 degrees
// off: dsc's two stages (single-scale, no early bound) against Open3D's RegistrationICP run the
// same way on the same points and normals, coarse (3 m, 20 iterations) then fine (1 m, 30).
TEST(Open3dParity, PointToPlaneIcpIsOpen3dsBitForBit) {
  omp_set_num_threads(1);
  dsc::RegistrationConfig cfg;
  cfg.coarse_voxel_size = 0.0;
  cfg.min_coarse_fitness = 0.0;
  const auto s = scans(cfg);
  const Eigen::Matrix4d initial = dsc::test::pose_xyz_yaw(1.0 + 1.2, -0.6 - 0.9, 0.0, 0.2 + 8.0 * M_PI / 180.0);
  const dsc::PreparedScan query = dsc::prepare_registration(s.query, cfg);
  for (const dsc::Scan* target : {&s.match, &s.other}) {
    const dsc::PreparedScan match = dsc::prepare_registration(*target, cfg);
    const auto r = dsc::register_scans(query, match, initial, cfg);
    const auto src = open3d_cloud(query), tgt = open3d_cloud(match);
    const auto coarse = o3r::RegistrationICP(src, tgt, cfg.coarse_distance, initial,
                                             o3r::TransformationEstimationPointToPlane(),
                                             o3r::ICPConvergenceCriteria(1e-6, 1e-6, cfg.coarse_iterations));
    const auto fine = o3r::RegistrationICP(src, tgt, cfg.fine_distance, coarse.transformation_,
                                           o3r::TransformationEstimationPointToPlane(),
                                           o3r::ICPConvergenceCriteria(1e-6, 1e-6, cfg.fine_iterations));
    ASSERT_FALSE(fine.correspondence_set_.empty());
    EXPECT_TRUE(r.pose == fine.transformation_) << r.pose << "\n\n" << fine.transformation_;
    EXPECT_EQ(r.rmse, fine.inlier_rmse_);
  }
}
