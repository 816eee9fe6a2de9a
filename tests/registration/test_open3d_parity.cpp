// dsc's point-to-plane ICP runs Open3D's RegistrationICP step for step on a k-d tree kept with the
// prepared match scan (not rebuilt in every call) and a search that prunes beyond the
// correspondence distance: its poses, RMSE and correspondences are Open3D's, bit for bit.
#include <gtest/gtest.h>
#include <omp.h>

#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

#include "dsc/registration.hpp"
#include "synthetic_scene.hpp"

namespace {

namespace o3r = open3d::pipelines::registration;

// A cloud as prepare_registration makes it: the points in double, normals from 15 neighbours.
open3d::geometry::PointCloud open3d_cloud(const dsc::Scan& s, int neighbours) {
  open3d::geometry::PointCloud pc;
  for (Eigen::Index i = 0; i < s.cols(); ++i) pc.points_.push_back(s.col(i).cast<double>());
  pc.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(neighbours), true);
  return pc;
}

}  // namespace

// Two scans of two scenes' places (a true pair and a false one), from a pose 1.5 m and 8 degrees
// off: dsc's two stages (single-scale, no early bound) against Open3D's RegistrationICP run the
// same way, coarse (3 m, 20 iterations) then fine (1 m, 30).
TEST(Open3dParity, PointToPlaneIcpIsOpen3dsBitForBit) {
  omp_set_num_threads(1);
  dsc::RegistrationConfig cfg;
  cfg.coarse_voxel_size = 0.0;
  cfg.min_coarse_fitness = 0.0;
  const dsc::Scan match =
      dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(4), Eigen::Matrix4d::Identity()), cfg);
  const dsc::Scan query = dsc::prepare_scan(
      dsc::test::scan_from(dsc::test::scene_points(4), dsc::test::pose_xyz_yaw(1.0, -0.6, 0.0, 0.2)), cfg);
  const dsc::Scan other =
      dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(7), Eigen::Matrix4d::Identity()), cfg);
  const Eigen::Matrix4d initial = dsc::test::pose_xyz_yaw(1.0 + 1.2, -0.6 - 0.9, 0.0, 0.2 + 8.0 * M_PI / 180.0);
  for (const dsc::Scan* target : {&match, &other}) {
    const auto r = dsc::register_scans(query, *target, initial, cfg);
    const auto src = open3d_cloud(query, cfg.neighbours), tgt = open3d_cloud(*target, cfg.neighbours);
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
