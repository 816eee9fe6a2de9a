#include "dsc/pose_graph.hpp"

#include <memory>
#include <string>

#ifdef DSC_HAVE_CERES
#include <ceres/ceres.h>
#endif
#include <Eigen/Geometry>

#include "dsc/error.hpp"

namespace dsc {

#ifdef DSC_HAVE_CERES
namespace {

// The residual of g2o's EDGE_SE3:QUAT: the error pose E = measured^-1 * (T_a^-1 T_b), as
// [translation of E, 2 vec(q_E)] (q_E with w >= 0, as g2o's), whitened by the square root of the
// information: g2o's error with the rotation part doubled, so per radian. To first order it is
// the right perturbation [rho, phi] of the measurement (T_ab = measured * exp([rho, phi])), in the
// second vertex's frame: the frame in which registration gives a loop's information
// (Registration::information). Ceres' pose_graph_3d example measures both parts in the first
// vertex's frame instead; the two agree only for information that is isotropic per block.
struct RelativePoseError {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
  Eigen::Matrix<double, 6, 6> sqrt_info;

  template <typename T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(pa), p_b(pb);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
    const Eigen::Quaternion<T> q_a_inv = q_a.conjugate();
    const Eigen::Quaternion<T> q_ab = q_a_inv * q_b;
    const Eigen::Matrix<T, 3, 1> p_ab = q_a_inv * (p_b - p_a);
    const Eigen::Quaternion<T> q_m_inv = q.conjugate().template cast<T>();
    const Eigen::Quaternion<T> dq = q_m_inv * q_ab;
    Eigen::Map<Eigen::Matrix<T, 6, 1>> res(r);
    res.template head<3>() = q_m_inv * (p_ab - p.template cast<T>());
    // g2o's quaternion has w >= 0 (q and -q are one rotation): without it an error pose whose
    // quaternion lands in the other hemisphere (vertex headings either side of +-180 degrees)
    // flips the sign of the rotation residual against the translation's, and with it the
    // translation-rotation part of the information.
    res.template tail<3>() = (dq.w() < T(0) ? T(-2.0) : T(2.0)) * dq.vec();
    res.applyOnTheLeft(sqrt_info.template cast<T>());
    return true;
  }
};

}  // namespace
#endif

Information6 odometry_information(double sigma_translation, double sigma_rotation) {
  Information6 I = Information6::Zero();
  I.diagonal() << Eigen::Vector3d::Constant(1.0 / (sigma_translation * sigma_translation)),
      Eigen::Vector3d::Constant(1.0 / (sigma_rotation * sigma_rotation));
  return I;
}

PoseGraph odometry_graph(const std::vector<Eigen::Matrix4d>& poses, const Information6& information) {
  PoseGraph g;
  g.poses = poses;
  for (std::size_t i = 1; i < poses.size(); ++i)
    g.edges.push_back({i - 1, i, poses[i - 1].inverse() * poses[i], information, false});
  return g;
}

#ifndef DSC_HAVE_CERES
// A build without Ceres (DSC_WITH_CERES=OFF): graphs, files, drift and ATE, no optimiser.
bool pose_graph_optimizer_available() noexcept { return false; }

PoseGraphSummary optimize_pose_graph(PoseGraph&, const PoseGraphConfig&) {
  throw Error("pose-graph optimisation needs Ceres: this dsc was built with DSC_WITH_CERES=OFF");
}
#else
bool pose_graph_optimizer_available() noexcept { return true; }

PoseGraphSummary optimize_pose_graph(PoseGraph& g, const PoseGraphConfig& config) {
  PoseGraphSummary out;
  const std::size_t n = g.poses.size();
  if (n == 0) return out;
  std::vector<Eigen::Vector3d> p(n);
  std::vector<Eigen::Quaterniond> q(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = g.poses[i].topRightCorner<3, 1>();
    q[i] = Eigen::Quaterniond(Eigen::Matrix3d(g.poses[i].topLeftCorner<3, 3>())).normalized();
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::EigenQuaternionManifold manifold;
  ceres::Problem problem(po);
  for (const PoseEdge& e : g.edges) {
    if (e.from >= n || e.to >= n)
      throw Error("pose graph: an edge joins vertices " + std::to_string(e.from) + " and " + std::to_string(e.to) +
                  " of a graph of " + std::to_string(n));
    if (!e.information.allFinite()) throw Error("pose graph: an edge's information is not finite");
    Eigen::LLT<Information6> llt(e.information);
    if (llt.info() != Eigen::Success) throw Error("pose graph: an edge's information is not positive definite");
    RelativePoseError cost;
    cost.p = e.measurement.topRightCorner<3, 1>();
    cost.q = Eigen::Quaterniond(Eigen::Matrix3d(e.measurement.topLeftCorner<3, 3>())).normalized();
    cost.sqrt_info = llt.matrixU();
    ceres::LossFunction* loss = nullptr;
    if (e.loop && config.loop_loss == PoseGraphConfig::Loss::Huber) loss = new ceres::HuberLoss(config.loss_scale);
    if (e.loop && config.loop_loss == PoseGraphConfig::Loss::Cauchy) loss = new ceres::CauchyLoss(config.loss_scale);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativePoseError, 6, 3, 4, 3, 4>(new RelativePoseError(cost)),
                             loss, p[e.from].data(), q[e.from].coeffs().data(), p[e.to].data(),
                             q[e.to].coeffs().data());
  }
  for (std::size_t i = 0; i < n; ++i)
    if (problem.HasParameterBlock(q[i].coeffs().data())) problem.SetManifold(q[i].coeffs().data(), &manifold);
  if (!problem.HasParameterBlock(p[0].data())) return out;
  problem.SetParameterBlockConstant(p[0].data());
  problem.SetParameterBlockConstant(q[0].coeffs().data());

  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  opt.max_num_iterations = config.max_iterations;
  opt.num_threads = config.threads;
  opt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = int(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = q[i].normalized().toRotationMatrix();
    T.topRightCorner<3, 1>() = p[i];
    g.poses[i] = T;
  }
  return out;
}

#endif  // DSC_HAVE_CERES

}  // namespace dsc
