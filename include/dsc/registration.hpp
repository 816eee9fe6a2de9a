#pragma once
// Geometric verification of a loop candidate: the two scans are registered (Open3D's
// point-to-plane ICP, or generalized ICP) from an initial yaw, coarse then fine, on range-cropped,
// voxel-downsampled points; the loop is accepted when the fine alignment overlaps enough, fits
// tightly and is well constrained in every direction. Choices and measured numbers:
// docs/loop_closure.md.
//
//   const auto q = dsc::prepare_scan(query_cloud, cfg), m = dsc::prepare_scan(match_cloud, cfg);
//   const auto r = dsc::register_scans(q, m, dsc::yaw_pose(yaw), cfg);
//   if (r.accepted) ... r.pose (the query scan's pose in the match scan's LiDAR frame) ...
//
// A scan that takes part in several registrations (a query tried against several candidates, a
// map frame that is a candidate of several queries) is made ready once: its normals are
// estimated once (prepare_registration), not in every register_scans call. The results are the
// same bit for bit.
#include <memory>

#include <Eigen/Core>

#include "dsc/point_cloud.hpp"

namespace dsc {

struct RegistrationConfig {
  // Point-to-plane by default: on the validation drives it accepts the same loops as
  // generalized ICP at a third of the CPU time (docs/loop_closure.md).
  enum class Algorithm { GeneralizedIcp, PointToPlane };
  Algorithm algorithm = Algorithm::PointToPlane;

  // Scan preparation: points closer than min_range (the vehicle itself) or farther than
  // max_range (in x-y) are dropped, the rest averaged per voxel_size cube.
  double min_range = 3.0;
  double max_range = 50.0;
  double voxel_size = 1.0;
  int neighbours = 15;               // k of the covariance / normal estimates
  // OpenMP threads Open3D may use inside one prepare / register call (set on the calling thread
  // for the call's duration, then restored). 1: a registration costs one core, so the calls
  // can run beside dsc loop's describe() workers and other work without oversubscribing the
  // machine, and Open3D's parallel sums are in one fixed order (results do not depend on the
  // machine's core count).
  int threads = 1;

  // Two stages: a coarse one (wide correspondences: absorbs the initial yaw's 6-degree steps and
  // a few metres of offset) and a fine one, where fitness and RMSE are measured.
  double coarse_distance = 3.0;      // metres, maximum correspondence distance
  int coarse_iterations = 20;
  double fine_distance = 1.0;
  int fine_iterations = 30;
  // Early rejection: the coarse fitness (the fitness below, measured at the coarse stage's pose)
  // of a registration that ends accepted is high already; one below this is rejected without
  // the fine stage (most candidates of other places). 0 runs every fine stage. Chosen on the
  // validation drives so that no loop accepted without it is lost there (docs/loop_closure.md).
  double min_coarse_fitness = 0.75;

  // Acceptance (chosen on the validation drives, docs/loop_closure.md).
  // Fitness: the share of the query's structure points (surface normal with |z| < max_normal_z:
  // walls, poles, vehicles; not the ground, which matches ground anywhere) that have a match
  // point within fine_distance after the alignment.
  double max_normal_z = 0.7;
  double min_fitness = 0.85;
  double max_rmse = 0.55;            // metres, RMSE of those correspondences
  double max_translation = 2.75;     // metres: the estimated offset; a loop is a revisit within 3 m
  // The point of the vehicle whose displacement max_translation bounds, in the LiDAR frame: the
  // LiDAR itself by default. Where the ground truth names another point (KITTI's poses are
  // camera 0's, 0.27-0.33 m ahead of the LiDAR), `dsc loop` sets that point (from calib.txt), so
  // that a loop is accepted by the same revisit rule that scores it: a reverse revisit moves the
  // two points' offsets apart by up to twice the lever arm.
  Eigen::Vector3d revisit_point = Eigen::Vector3d::Zero();
  // Weakest direction: the smallest eigenvalue of the translation block of the information
  // matrix divided by the inlier count (1 = every inlier constrains every direction fully).
  // Low values are corridors and open fields, where ICP slides.
  double min_constraint = 0.02;

  // Information matrix scale: information = (J^T J) / max(rmse, sigma_floor)^2.
  double sigma_floor = 0.05;
};

// False in a build without Open3D (DSC_WITH_OPEN3D=OFF): prepare_scan and register_scans then
// throw dsc::Error, and loop closure runs unverified only.
bool registration_available() noexcept;

// A scan as registration uses it: points (LiDAR frame, metres), one per column.
using Scan = Eigen::Matrix3Xf;

Scan prepare_scan(const PointCloud& cloud, const RegistrationConfig& config = {});

struct RegistrationResult {
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();  // source (query) in target's (match's) frame
  double fitness = 0.0;   // share of source structure points with a target point within fine_distance
  double rmse = 0.0;      // metres, of those correspondences
  double constraint = 0.0;  // weakest-direction constraint (see RegistrationConfig::min_constraint)
  // The fitness at the coarse stage's pose (RegistrationConfig::min_coarse_fitness). Where it
  // was below that bound, the fine stage did not run: pose, fitness and rmse are the coarse
  // stage's, constraint and information 0.
  double coarse_fitness = 0.0;
  bool coarse_rejected = false;
  // 6x6 information of `pose`, order x y z, then rotation about x y z (g2o's EDGE_SE3:QUAT order),
  // on a right perturbation of the pose (pose * exp([rho, phi])): in the query scan's frame.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  bool accepted = false;
};

// A scan ready for registration: its points with their normals (neighbours of
// RegistrationConfig), estimated once. Immutable, cheap to copy (shared), thread-safe to use.
class PreparedScan {
 public:
  PreparedScan() = default;  // empty: registers as a rejected result
  std::size_t size() const noexcept;
  bool empty() const noexcept { return size() == 0; }
  int neighbours() const noexcept { return neighbours_; }
  struct Impl;
  const Impl* impl() const noexcept { return impl_.get(); }

 private:
  friend PreparedScan prepare_registration(const Scan&, const RegistrationConfig&);
  std::shared_ptr<const Impl> impl_;
  int neighbours_ = 0;
};

PreparedScan prepare_registration(const Scan& scan, const RegistrationConfig& config = {});

// Registers `source` onto `target` from `initial` (source in target's frame) and judges it.
// Empty or tiny scans give a rejected result, not an error.
RegistrationResult register_scans(const Scan& source, const Scan& target, const Eigen::Matrix4d& initial,
                                  const RegistrationConfig& config = {});
// The same on scans made ready once (the same result as from their Scans). Scans prepared with
// another `neighbours` than config's are an error.
RegistrationResult register_scans(const PreparedScan& source, const PreparedScan& target,
                                  const Eigen::Matrix4d& initial, const RegistrationConfig& config = {});

// A pure rotation about z (radians) as a 4x4 pose: the initial guess from a descriptor's yaw.
Eigen::Matrix4d yaw_pose(double yaw);

// How far the revisit point (RegistrationConfig::revisit_point) of the query lies from the
// match's, given `pose` (the query scan's pose in the match scan's LiDAR frame): the offset
// that RegistrationConfig::max_translation bounds.
double revisit_offset(const Eigen::Matrix4d& pose, const RegistrationConfig& config);

}  // namespace dsc
