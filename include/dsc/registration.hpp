#pragma once
// Geometric verification of a loop candidate: an initial pose search over every yaw and
// translations of +-12 m (correlative scan matching on a bird's-eye grid), then the two scans
// registered (Open3D's point-to-plane ICP, or generalized ICP), coarse then fine, on
// range-cropped, voxel-downsampled points; the loop is accepted when the fine alignment overlaps
// enough, fits tightly and is well constrained in every direction. Choices and measured numbers:
// docs/loop_closure.md.
//
//   const auto q = dsc::prepare_registration(dsc::prepare_scan(query_cloud, cfg), cfg);
//   const auto m = dsc::prepare_registration(dsc::prepare_scan(match_cloud, cfg), cfg);
//   const auto r = dsc::verify_scans(q, m, cfg);          // or register_scans(q, m, initial, cfg)
//   if (r.accepted) ... r.pose (the query scan's pose in the match scan's LiDAR frame) ...
//
// A scan that takes part in several registrations (a query tried against several candidates, a
// map frame that is a candidate of several queries) is made ready once: its normals are
// estimated once (prepare_registration), not in every register_scans call. The results are the
// same bit for bit.
#include <memory>
#include <vector>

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
  // The coarse stage's query points: those of voxel_size averaged again per cube of this size
  // (metres; 0: the scan's own points). Fewer points, the same correspondence distance: a
  // multi-scale ICP. The fitness checks and the fine stage use every point. On the validation
  // drives it accepts the same loops at half the verification CPU (docs/loop_closure.md).
  double coarse_voxel_size = 2.0;
  double fine_distance = 1.0;
  int fine_iterations = 30;
  // Early rejection: the coarse fitness (the fitness below, measured at the coarse stage's pose)
  // of a registration that ends accepted is high already; one below this is rejected without
  // the fine stage (most candidates of other places). 0 runs every fine stage. Chosen on the
  // validation drives so that no loop accepted without it is lost there (docs/loop_closure.md).
  double min_coarse_fitness = 0.75;
  // Earlier rejection (0: off): the same fitness at the initial pose, before any iteration
  // (min_initial_fitness), and after the first check_iterations coarse iterations
  // (min_check_fitness; the coarse stage then goes on from there). A candidate of another place
  // does not converge, so it would otherwise run every coarse iteration before it is rejected.
  double min_initial_fitness = 0.0;
  int check_iterations = 5;
  double min_check_fitness = 0.0;

  // Acceptance (chosen on the validation drives, docs/loop_closure.md).
  // Fitness: the share of the query's structure points (surface normal with |z| < max_normal_z:
  // walls, poles, vehicles; not the ground, which matches ground anywhere) that have a match
  // point within fine_distance after the alignment, counted over the points the match scan can
  // see (that land within min_range..max_range of the match's sensor and within the elevations
  // its own points span): two scans 9 m apart, or of two LiDARs with other vertical fields of
  // view, share less of what they see, not less of their fit.
  double max_normal_z = 0.7;
  double min_fitness = 0.85;
  double max_rmse = 0.55;            // metres, RMSE of those correspondences
  // Metres: the largest estimated offset of the two sensors a loop may have. Not a revisit
  // radius: a correct relative pose is a loop constraint at any distance the scans share enough
  // of; this is the range the initial pose search covers.
  double max_offset = 15.0;
  // Weakest direction: the smallest eigenvalue of the translation block of the information
  // matrix divided by the inlier count (1 = every inlier constrains every direction fully).
  // Low values are corridors and open fields, where ICP slides.
  double min_constraint = 0.02;

  // Initial pose search (verify_scans): correlative scan matching (Olson, ICRA 2009) of the
  // two scans' structure points on a bird's-eye grid of search_cell metres, over every yaw at
  // search_yaw_step_deg and every translation within +-search_window metres in x and y; ICP
  // starts from the best distinct poses. It needs no yaw from a descriptor, so it survives a
  // descriptor's yaw error, reverse revisits and sideways offsets.
  double search_cell = 1.0;          // metres
  double search_window = 12.0;       // metres, each of x and y
  double search_yaw_step_deg = 3.0;
  double search_radius = 30.0;       // metres: query points used (nearer ones move less with yaw)
  int search_points = 256;           // at most this many query structure points
  int search_hypotheses = 2;         // ICP from at most this many distinct best poses
  // Global registration where the search's poses fail: Open3D's FPFH features (radius 5 m) and
  // RANSAC feature matching give one more initial pose for ICP, for a candidate whose search
  // score reached min_search_score. It finds the same poses as the search on real revisits at
  // ~50x its cost (docs/loop_closure.md), so it is off by default.
  bool global_registration = false;
  // Cheap rejection: a candidate whose best search score (the mean grid value of the query's
  // points at that pose, in [0, 1]) is below this is rejected without ICP. 0 runs ICP always.
  // Chosen on the validation drives: every correct loop there scored >= 0.37.
  double min_search_score = 0.30;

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
  // The same fitness at the initial pose and after check_iterations, where those checks ran
  // (RegistrationConfig::min_initial_fitness, min_check_fitness > 0), else -1. A registration
  // they rejected is coarse_rejected, its pose the one checked, coarse_fitness that fitness.
  double initial_fitness = -1.0;
  double check_fitness = -1.0;
  // verify_scans: the score of the initial pose search's hypothesis ICP started from (0 for
  // register_scans), and whether the search alone rejected the candidate (no ICP ran).
  double search_score = 0.0;
  bool search_rejected = false;
  int hypotheses = 0;     // ICP runs (initial poses tried) in verify_scans
  bool global = false;    // the accepted (or last) ICP started from the global registration's pose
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
  // The points (LiDAR frame, metres) and their unit surface normals (sign arbitrary), one per
  // column, as the registration uses them.
  Eigen::Matrix3Xd points() const;
  Eigen::Matrix3Xd normals() const;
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

// The estimated offset of the two sensors (metres) given `pose`: what max_offset bounds.
double sensor_offset(const Eigen::Matrix4d& pose);

// An initial pose of the source (query) in the target's (match's) frame and its search score.
struct PoseHypothesis {
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  double score = 0.0;  // mean grid value of the source's search points at the pose, in [0, 1]
};
// The initial pose search of verify_scans: up to search_hypotheses distinct poses (yaw apart by
// more than 10 degrees or translation by more than 3 m), best first. Empty for scans without
// structure points.
std::vector<PoseHypothesis> search_initial_poses(const PreparedScan& source, const PreparedScan& target,
                                                 const RegistrationConfig& config = {});

// The verification of a loop candidate: the initial pose search, then register_scans from each
// hypothesis in order until one is accepted (the accepted result, else the best hypothesis's).
RegistrationResult verify_scans(const PreparedScan& source, const PreparedScan& target,
                                const RegistrationConfig& config = {});

}  // namespace dsc
