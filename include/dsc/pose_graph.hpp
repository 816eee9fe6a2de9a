#pragma once
// A pose graph of odometry and loop edges, its optimisation with Ceres (robust loss on loops),
// the files SLAM back ends exchange (g2o, TUM; KITTI's poses.txt is dsc/io.hpp's read_poses /
// write_poses), drifting odometry made from ground truth, and the absolute trajectory error.
//
//   dsc::PoseGraph g = dsc::odometry_graph(lidar_poses, dsc::odometry_information(0.02, 0.001));
//   g.edges.push_back({match, query, relative_pose, information, true});
//   dsc::optimize_pose_graph(g, {});   // g.poses corrected
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

namespace dsc {

// Order x y z, rotation x y z (g2o's), on the right perturbation of an edge's measurement: the
// error [translation, rotation vector] of measurement^-1 * (T_from^-1 T_to), in the frame of `to`.
using Information6 = Eigen::Matrix<double, 6, 6>;

struct PoseEdge {
  std::size_t from = 0, to = 0;
  Eigen::Matrix4d measurement = Eigen::Matrix4d::Identity();  // pose of `to` in the frame of `from`
  Information6 information = Information6::Identity();
  bool loop = false;  // loop edges get the robust loss
};

struct PoseGraph {
  std::vector<Eigen::Matrix4d> poses;  // vertex i's pose in the world frame
  std::vector<PoseEdge> edges;
};

// Odometry information with independent sigmas (metres, radians) per axis.
Information6 odometry_information(double sigma_translation, double sigma_rotation);
// A chain of odometry edges between consecutive poses, each measuring the poses' relative motion.
PoseGraph odometry_graph(const std::vector<Eigen::Matrix4d>& poses, const Information6& information);

struct PoseGraphConfig {
  enum class Loss { None, Huber, Cauchy };
  Loss loop_loss = Loss::Huber;  // convex: converges from large drift, bounds a wrong loop's pull
  double loss_scale = 3.0;       // in whitened residual units (sigmas)
  int max_iterations = 100;
  int threads = 1;
};

struct PoseGraphSummary {
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  bool converged = false;
};

// Optimises g.poses in place (vertex 0 fixed). Throws dsc::Error on an edge naming no vertex, and
// in a build without Ceres (DSC_WITH_CERES=OFF), where pose_graph_optimizer_available() is false.
bool pose_graph_optimizer_available() noexcept;
PoseGraphSummary optimize_pose_graph(PoseGraph& g, const PoseGraphConfig& config = {});

// g2o: "VERTEX_SE3:QUAT id x y z qx qy qz qw" per pose (id = the index in g.poses), "FIX 0",
// "EDGE_SE3:QUAT from to x y z qx qy qz qw" + the 21 upper-triangular information values per
// edge, row by row. The information is in g2o's own units: its error is [translation, vec(q)]
// (w >= 0), about half the rotation vector, so the file holds D I D with D = diag(1,1,1,2,2,2)
// (rotation block x4, translation-rotation blocks x2) and g2o's chi2 is the chi2 per radian.
// read_g2o divides it back (exactly: powers of two). Written atomically; reading checks every
// line (dsc::Error naming the file and line) and accepts "FIX 0" only (the vertex
// optimize_pose_graph holds). read_g2o marks no edge as a loop unless `loop_if_not_consecutive`
// (|from - to| != 1).
void write_g2o(const std::filesystem::path& path, const PoseGraph& g);
PoseGraph read_g2o(const std::filesystem::path& path, bool loop_if_not_consecutive = true);

// TUM: "timestamp tx ty tz qx qy qz qw" a line ('#' comments skipped).
struct TimedPoses {
  std::vector<double> times;
  std::vector<Eigen::Matrix4d> poses;
};
void write_tum(const std::filesystem::path& path, const TimedPoses& trajectory);
TimedPoses read_tum(const std::filesystem::path& path);

// Drifting odometry from ground truth: each relative motion D_i = P_{i-1}^-1 P_i is perturbed as
// D_i * exp(e_i), e_i ~ N(0, diag) with translation sigma `translation_fraction` * |t_i| (x, y),
// `vertical_fraction` * |t_i| (z), rotation sigma `rotation_sigma` (roll, pitch) and
// `yaw_sigma` (yaw) per step, plus a constant yaw bias drawn once per seed from
// N(0, yaw_bias_sigma^2) radians per metre driven (gyro bias: what makes odometry bend).
struct DriftConfig {
  double translation_fraction = 0.01;
  double vertical_fraction = 0.002;
  double rotation_sigma = 1e-4;
  double yaw_sigma = 3e-4;
  double yaw_bias_sigma = 2e-5;
};
std::vector<Eigen::Matrix4d> simulate_drift(const std::vector<Eigen::Matrix4d>& poses, const DriftConfig& config,
                                            std::uint64_t seed);
// The information of one odometry step `step` (P_{i-1}^-1 P_i) under the model simulate_drift
// draws from, in PoseEdge's order and frame: translation sigmas of the fraction of its length
// (at least min_sigma_m, for a standing vehicle), the rotation sigmas (at least 1e-6 rad; the yaw
// bias left out).
Information6 drift_information(const Eigen::Matrix4d& step, const DriftConfig& config, double min_sigma_m = 1e-3);
// A chain of odometry edges each weighed by drift_information of its measured step.
PoseGraph odometry_graph(const std::vector<Eigen::Matrix4d>& poses, const DriftConfig& model);

// Absolute trajectory error: RMSE of positions after the SE(3) alignment (Umeyama, no scale)
// of `estimate` onto `truth`. Same sizes, >= 3 poses.
double ate_rmse(const std::vector<Eigen::Matrix4d>& estimate, const std::vector<Eigen::Matrix4d>& truth);
// The same residuals split into the horizontal (x, y of truth's frame) and vertical (z) parts:
// rmse^2 = horizontal^2 + vertical^2.
struct AteParts {
  double rmse = 0.0, horizontal = 0.0, vertical = 0.0;
};
AteParts ate_parts(const std::vector<Eigen::Matrix4d>& estimate, const std::vector<Eigen::Matrix4d>& truth);

}  // namespace dsc
