#include "dsc/registration.hpp"

#include <cmath>
#include <memory>
#include <string>

#include <Eigen/Eigenvalues>

#include "dsc/error.hpp"
#ifdef DSC_HAVE_OPEN3D
#include <omp.h>

#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/GeneralizedICP.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#endif

namespace dsc {

Eigen::Matrix4d yaw_pose(double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<2, 2>() << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return T;
}

double revisit_offset(const Eigen::Matrix4d& pose, const RegistrationConfig& config) {
  const Eigen::Vector3d& c = config.revisit_point;
  return (pose.topLeftCorner<3, 3>() * c + pose.topRightCorner<3, 1>() - c).norm();
}

#ifndef DSC_HAVE_OPEN3D
// A build without Open3D (DSC_WITH_OPEN3D=OFF): loops are found but not verified.
bool registration_available() noexcept { return false; }

namespace {
[[noreturn]] void no_open3d() {
  throw Error("loop verification needs Open3D: this dsc was built with DSC_WITH_OPEN3D=OFF (unverified loop "
              "closure only: LoopClosureConfig::verify = false, dsc loop --no-verify)");
}
}  // namespace

Scan prepare_scan(const dsc::PointCloud&, const RegistrationConfig&) { no_open3d(); }

struct PreparedScan::Impl {};
std::size_t PreparedScan::size() const noexcept { return 0; }
PreparedScan prepare_registration(const Scan&, const RegistrationConfig&) { no_open3d(); }

RegistrationResult register_scans(const Scan&, const Scan&, const Eigen::Matrix4d&, const RegistrationConfig&) {
  no_open3d();
}
RegistrationResult register_scans(const PreparedScan&, const PreparedScan&, const Eigen::Matrix4d&,
                                  const RegistrationConfig&) {
  no_open3d();
}
#else
bool registration_available() noexcept { return true; }

namespace {

namespace o3r = open3d::pipelines::registration;
using O3Cloud = open3d::geometry::PointCloud;

// Open3D's OpenMP team size on the calling thread for one call, restored after it.
class OmpThreads {
 public:
  explicit OmpThreads(int n) : old_(omp_get_max_threads()) { omp_set_num_threads(std::max(1, n)); }
  ~OmpThreads() { omp_set_num_threads(old_); }
  OmpThreads(const OmpThreads&) = delete;
  OmpThreads& operator=(const OmpThreads&) = delete;

 private:
  int old_;
};


}  // namespace

struct PreparedScan::Impl {
  O3Cloud cloud;
};

std::size_t PreparedScan::size() const noexcept { return impl_ ? impl_->cloud.points_.size() : 0; }

PreparedScan prepare_registration(const Scan& s, const RegistrationConfig& c) {
  const OmpThreads threads(c.threads);
  auto impl = std::make_shared<PreparedScan::Impl>();
  O3Cloud& pc = impl->cloud;
  pc.points_.resize(std::size_t(s.cols()));
  for (Eigen::Index i = 0; i < s.cols(); ++i) pc.points_[std::size_t(i)] = s.col(i).cast<double>();
  if (pc.points_.size() > std::size_t(c.neighbours))
    pc.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(c.neighbours), /*fast_normal_computation=*/true);
  PreparedScan out;
  out.impl_ = std::move(impl);
  out.neighbours_ = c.neighbours;
  return out;
}

Scan prepare_scan(const dsc::PointCloud& cloud, const RegistrationConfig& c) {
  const OmpThreads threads(c.threads);
  O3Cloud pc;
  pc.points_.reserve(cloud.size());
  const double r0 = c.min_range * c.min_range, r1 = c.max_range * c.max_range;
  for (const auto& p : cloud.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const double r = double(p.x) * p.x + double(p.y) * p.y;
    if (r < r0 || r > r1) continue;
    pc.points_.emplace_back(p.x, p.y, p.z);
  }
  const auto down = c.voxel_size > 0 ? pc.VoxelDownSample(c.voxel_size) : std::make_shared<O3Cloud>(pc);
  Scan s(3, Eigen::Index(down->points_.size()));
  for (std::size_t i = 0; i < down->points_.size(); ++i) s.col(Eigen::Index(i)) = down->points_[i].cast<float>();
  return s;
}

RegistrationResult register_scans(const Scan& source, const Scan& target, const Eigen::Matrix4d& initial,
                                  const RegistrationConfig& c) {
  return register_scans(prepare_registration(source, c), prepare_registration(target, c), initial, c);
}

RegistrationResult register_scans(const PreparedScan& source, const PreparedScan& target,
                                  const Eigen::Matrix4d& initial, const RegistrationConfig& c) {
  RegistrationResult out;
  out.pose = initial;
  const std::size_t min_points = std::size_t(std::max(c.neighbours + 1, 10));
  if (source.size() < min_points || target.size() < min_points) return out;
  if (source.neighbours() != c.neighbours || target.neighbours() != c.neighbours)
    throw Error("register_scans: a scan was prepared with " +
                    std::to_string(source.neighbours() != c.neighbours ? source.neighbours() : target.neighbours()) +
                    " neighbours, the configuration has " + std::to_string(c.neighbours),
                Error::Kind::BadInput);
  const OmpThreads threads(c.threads);
  const O3Cloud* const src = &source.impl()->cloud;
  const O3Cloud* const tgt = &target.impl()->cloud;

  auto run = [&](double distance, int iterations, const Eigen::Matrix4d& init) {
    const o3r::ICPConvergenceCriteria crit(1e-6, 1e-6, iterations);
    if (c.algorithm == RegistrationConfig::Algorithm::GeneralizedIcp)
      return o3r::RegistrationGeneralizedICP(*src, *tgt, distance, init, o3r::TransformationEstimationForGeneralizedICP(),
                                             crit);
    return o3r::RegistrationICP(*src, *tgt, distance, init, o3r::TransformationEstimationPointToPlane(), crit);
  };
  // Fitness over the structure (points whose surface is not horizontal: walls, poles, cars):
  // the ground matches ground anywhere, so it says nothing about the place.
  auto structure = [&](std::size_t i) { return !src->HasNormals() || std::abs(src->normals_[i].z()) < c.max_normal_z; };
  std::size_t total = 0;
  for (std::size_t i = 0; i < src->points_.size(); ++i) total += structure(i);
  auto fitness = [&](const o3r::CorrespondenceSet& corr) {
    std::size_t matched = 0;
    for (const auto& ij : corr) matched += structure(std::size_t(ij(0)));
    return total ? double(matched) / double(total) : 0.0;
  };
  const auto coarse = run(c.coarse_distance, c.coarse_iterations, initial);
  const auto at_coarse = o3r::EvaluateRegistration(*src, *tgt, c.fine_distance, coarse.transformation_);
  out.coarse_fitness = fitness(at_coarse.correspondence_set_);
  if (out.coarse_fitness < c.min_coarse_fitness) {
    out.pose = coarse.transformation_;
    out.fitness = out.coarse_fitness;
    out.rmse = at_coarse.inlier_rmse_;
    out.coarse_rejected = true;
    return out;
  }
  const auto fine = run(c.fine_distance, c.fine_iterations, coarse.transformation_);
  out.pose = fine.transformation_;
  out.rmse = fine.inlier_rmse_;
  out.fitness = fitness(fine.correspondence_set_);

  // Point-to-plane information on a right perturbation of the pose: residual n_t . (T s - t),
  // Jacobian [n_s^T, (s x n_s)^T] with n_s = R^T n_t.
  const Eigen::Matrix3d R = out.pose.topLeftCorner<3, 3>();
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  double sq = 0.0;
  const auto& corr = fine.correspondence_set_;
  for (const auto& ij : corr) {
    const Eigen::Vector3d s = src->points_[std::size_t(ij(0))];
    const Eigen::Vector3d& t = tgt->points_[std::size_t(ij(1))];
    const Eigen::Vector3d nt = tgt->HasNormals() ? tgt->normals_[std::size_t(ij(1))] : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d ns = R.transpose() * nt;
    Eigen::Matrix<double, 6, 1> J;
    J << ns, s.cross(ns);
    H += J * J.transpose();
    const double r = nt.dot(R * s + out.pose.topRightCorner<3, 1>() - t);
    sq += r * r;
  }
  if (!corr.empty()) {
    out.constraint = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(H.topLeftCorner<3, 3>(), Eigen::EigenvaluesOnly)
                         .eigenvalues()(0) /
                     double(corr.size());
    const double sigma = std::max(std::sqrt(sq / double(corr.size())), c.sigma_floor);
    out.information = H / (sigma * sigma);
  }
  out.accepted = out.fitness >= c.min_fitness && out.rmse <= c.max_rmse && out.constraint >= c.min_constraint &&
                 revisit_offset(out.pose, c) <= c.max_translation;
  return out;
}

#endif  // DSC_HAVE_OPEN3D

}  // namespace dsc
