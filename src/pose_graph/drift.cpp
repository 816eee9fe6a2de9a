// Drifting odometry made from ground truth, and the absolute trajectory error.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/pose_graph.hpp"

namespace dsc {

std::vector<Eigen::Matrix4d> simulate_drift(const std::vector<Eigen::Matrix4d>& poses, const DriftConfig& c,
                                            std::uint64_t seed) {
  std::vector<Eigen::Matrix4d> out;
  if (poses.empty()) return out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const double bias = c.yaw_bias_sigma * g(rng);
  out.push_back(poses[0]);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Matrix4d D = poses[i - 1].inverse() * poses[i];
    const double len = D.topRightCorner<3, 1>().norm();
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity();
    const Eigen::Vector3d rot(c.rotation_sigma * g(rng), c.rotation_sigma * g(rng), c.yaw_sigma * g(rng) + bias * len);
    if (rot.norm() > 0) E.topLeftCorner<3, 3>() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
    E.topRightCorner<3, 1>() << c.translation_fraction * len * g(rng), c.translation_fraction * len * g(rng),
        c.vertical_fraction * len * g(rng);
    out.push_back(out.back() * D * E);
  }
  return out;
}

Information6 drift_information(const Eigen::Matrix4d& step, const DriftConfig& c, double min_sigma_m) {
  const double len = step.topRightCorner<3, 1>().norm();
  const auto sq = [](double s) { return s * s; };
  const double t = sq(std::max(c.translation_fraction * len, min_sigma_m));
  const double z = sq(std::max(c.vertical_fraction * len, min_sigma_m));
  const double r = sq(std::max(c.rotation_sigma, 1e-6)), yaw = sq(std::max(c.yaw_sigma, 1e-6));
  Information6 I = Information6::Zero();
  I.diagonal() << 1.0 / t, 1.0 / t, 1.0 / z, 1.0 / r, 1.0 / r, 1.0 / yaw;
  return I;
}

PoseGraph odometry_graph(const std::vector<Eigen::Matrix4d>& poses, const DriftConfig& model) {
  PoseGraph g = odometry_graph(poses, Information6::Identity());
  for (auto& e : g.edges) e.information = drift_information(e.measurement, model);
  return g;
}

AteParts ate_parts(const std::vector<Eigen::Matrix4d>& estimate, const std::vector<Eigen::Matrix4d>& truth) {
  if (estimate.size() != truth.size() || estimate.size() < 3)
    throw Error("ate_rmse: " + std::to_string(estimate.size()) + " estimated poses for " + std::to_string(truth.size()) +
                " true ones (need equal counts, at least 3)");
  Eigen::Matrix3Xd a(3, Eigen::Index(estimate.size())), b(3, Eigen::Index(truth.size()));
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    a.col(Eigen::Index(i)) = estimate[i].topRightCorner<3, 1>();
    b.col(Eigen::Index(i)) = truth[i].topRightCorner<3, 1>();
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  const Eigen::Matrix3Xd d = (T.topLeftCorner<3, 3>() * a).colwise() + T.topRightCorner<3, 1>() - b;
  AteParts p;
  p.rmse = std::sqrt(d.colwise().squaredNorm().mean());
  p.horizontal = std::sqrt(d.topRows<2>().colwise().squaredNorm().mean());
  p.vertical = std::sqrt(d.row(2).squaredNorm() / double(d.cols()));
  return p;
}

double ate_rmse(const std::vector<Eigen::Matrix4d>& estimate, const std::vector<Eigen::Matrix4d>& truth) {
  return ate_parts(estimate, truth).rmse;
}

}  // namespace dsc
