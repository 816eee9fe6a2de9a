#include "dsc/registration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Eigenvalues>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#include <nanoflann.hpp>

#include "dsc/error.hpp"
#ifdef DSC_HAVE_OPEN3D
#include <omp.h>

#include <open3d/geometry/PointCloud.h>
#include <open3d/utility/Eigen.h>
#include <open3d/utility/Helper.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/GeneralizedICP.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Random.h>
#endif

namespace dsc {

Eigen::Matrix4d yaw_pose(double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<2, 2>() << std::cos(yaw), -std::sin(yaw), std::sin(yaw), std::cos(yaw);
  return T;
}

double sensor_offset(const Eigen::Matrix4d& pose) { return pose.topRightCorner<3, 1>().norm(); }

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
Eigen::Matrix3Xd PreparedScan::points() const { return Eigen::Matrix3Xd(3, 0); }
Eigen::Matrix3Xd PreparedScan::normals() const { return Eigen::Matrix3Xd(3, 0); }
PreparedScan prepare_registration(const Scan&, const RegistrationConfig&) { no_open3d(); }

RegistrationResult register_scans(const Scan&, const Scan&, const Eigen::Matrix4d&, const RegistrationConfig&) {
  no_open3d();
}
RegistrationResult register_scans(const PreparedScan&, const PreparedScan&, const Eigen::Matrix4d&,
                                  const RegistrationConfig&) {
  no_open3d();
}
std::vector<PoseHypothesis> search_initial_poses(const PreparedScan&, const PreparedScan&, const RegistrationConfig&) {
  no_open3d();
}
RegistrationResult verify_scans(const PreparedScan&, const PreparedScan&, const RegistrationConfig&) { no_open3d(); }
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

// The bird's-eye grid of a scan's structure points for the initial pose search: cells of
// `cell` metres, (2 half + 1)^2 of them centred on the sensor; 2 where a structure point lies, 1
// next to one (8-neighbourhood), else 0. And the scan's own search points (structure points
// within search_radius, at most search_points of them, evenly taken), as a query.
struct SearchGrid {
  double cell = 0.0;
  int half = 0;
  std::vector<std::uint8_t> value;  // row-major, y rows
  // The same values at every second cell, one grid per parity (py * 2 + px): cell (u, v) of
  // phase[p] is cell (2u + px, 2v + py) of value, so the search's 2-cell steps read contiguously.
  std::vector<std::uint8_t> phase[4];
  int phase_side = 0;
  std::vector<Eigen::Vector2d> points;
  int side() const { return 2 * half + 1; }
};

// A scan's points as nanoflann reads them.
struct PointsAdaptor {
  const std::vector<Eigen::Vector3d>* points = nullptr;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][Eigen::Index(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
// The k-d tree ICP finds a match scan's correspondences in: the tree Open3D's KDTreeFlann builds
// (nanoflann, leaf size 15, the points in their order), kept with the prepared scan instead of
// rebuilt in every ICP call.
using PointTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>, PointsAdaptor,
                                                      3, Eigen::Index>;

struct PreparedScan::Impl {
  O3Cloud cloud;
  // The k-d tree of `cloud`: made (once, thread-safe) by prepare_registration for the normals,
  // then searched by every registration onto this scan.
  mutable std::once_flag tree_once;
  mutable PointsAdaptor tree_points;
  mutable std::unique_ptr<PointTree> tree_index;
  const PointTree& tree() const {
    std::call_once(tree_once, [&] {
      tree_points.points = &cloud.points_;
      tree_index = std::make_unique<PointTree>(3, tree_points, nanoflann::KDTreeSingleIndexAdaptorParams(15));
    });
    return *tree_index;
  }
  // The cloud averaged per coarse_voxel cube (RegistrationConfig::coarse_voxel_size, where > 0),
  // for the coarse stage of a registration of this scan as the query: made at the first use
  // (thread-safe), so a scan that is only ever a match does not make it.
  double coarse_voxel = 0.0;
  mutable std::once_flag coarse_once;
  mutable std::shared_ptr<O3Cloud> coarse;
  const O3Cloud& coarse_cloud() const {
    std::call_once(coarse_once, [&] { coarse = cloud.VoxelDownSample(coarse_voxel); });
    return *coarse;
  }
  SearchGrid grid;
  // The elevations (radians, from the sensor) the scan's points span: 1st to 99th percentile.
  double min_elevation = -M_PI / 2, max_elevation = M_PI / 2;
  // FPFH features for the global registration, made at the first use (thread-safe).
  mutable std::once_flag fpfh_once;
  mutable std::shared_ptr<o3r::Feature> fpfh;
  const o3r::Feature& features() const {
    std::call_once(fpfh_once, [&] {
      fpfh = o3r::ComputeFPFHFeature(cloud, open3d::geometry::KDTreeSearchParamHybrid(5.0, 100));
    });
    return *fpfh;
  }
};

std::size_t PreparedScan::size() const noexcept { return impl_ ? impl_->cloud.points_.size() : 0; }

namespace {
Eigen::Matrix3Xd columns(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Matrix3Xd m(3, Eigen::Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.col(Eigen::Index(i)) = v[i];
  return m;
}
}  // namespace

Eigen::Matrix3Xd PreparedScan::points() const { return impl_ ? columns(impl_->cloud.points_) : Eigen::Matrix3Xd(3, 0); }
Eigen::Matrix3Xd PreparedScan::normals() const { return impl_ ? columns(impl_->cloud.normals_) : Eigen::Matrix3Xd(3, 0); }

namespace {

bool is_structure(const O3Cloud& pc, std::size_t i, const RegistrationConfig& c) {
  return !pc.HasNormals() || std::abs(pc.normals_[i].z()) < c.max_normal_z;
}

SearchGrid search_grid(const O3Cloud& pc, const RegistrationConfig& c) {
  SearchGrid g;
  if (!(c.search_cell > 0.0) || !std::isfinite(c.search_cell) || !(c.search_window >= 0.0) ||
      !(c.search_radius > 0.0) || c.search_points < 1)
    throw Error("registration: the initial pose search needs search_cell > 0, search_window >= 0, "
                "search_radius > 0 and search_points >= 1",
                Error::Kind::BadInput);
  g.cell = c.search_cell;
  g.half = int(std::ceil(std::max(c.max_range, c.search_radius + c.search_window) / c.search_cell)) + 2;
  const int side = g.side();
  g.value.assign(std::size_t(side) * std::size_t(side), 0);
  std::vector<Eigen::Vector2d> near;
  for (std::size_t i = 0; i < pc.points_.size(); ++i) {
    if (!is_structure(pc, i, c)) continue;
    const Eigen::Vector2d p = pc.points_[i].head<2>();
    const int x = int(std::lround(p.x() / g.cell)) + g.half, y = int(std::lround(p.y() / g.cell)) + g.half;
    if (x < 1 || y < 1 || x >= side - 1 || y >= side - 1) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        std::uint8_t& v = g.value[std::size_t(y + dy) * std::size_t(side) + std::size_t(x + dx)];
        v = std::max<std::uint8_t>(v, (dx == 0 && dy == 0) ? 2 : 1);
      }
    if (p.norm() <= c.search_radius) near.push_back(p);
  }
  g.phase_side = (side + 1) / 2;
  for (int p = 0; p < 4; ++p) {
    const int px = p % 2, py = p / 2;
    // 16 bytes of padding: the search reads its rows 16 bytes at a time.
    g.phase[p].assign(std::size_t(g.phase_side) * std::size_t(g.phase_side) + 16, 0);
    for (int v = 0; 2 * v + py < side; ++v)
      for (int u = 0; 2 * u + px < side; ++u)
        g.phase[p][std::size_t(v) * std::size_t(g.phase_side) + std::size_t(u)] =
            g.value[std::size_t(2 * v + py) * std::size_t(side) + std::size_t(2 * u + px)];
  }
  const std::size_t n = std::min(near.size(), std::size_t(c.search_points));
  for (std::size_t k = 0; k < n; ++k) g.points.push_back(near[k * near.size() / n]);
  return g;
}

}  // namespace

namespace {

// Normals as Open3D's EstimateNormals makes them (the covariance of each point's k nearest
// neighbours, Open3D's ComputeCovariance; the eigenvector of its smallest eigenvalue, (0, 0, 1)
// where there is none), with the neighbours from the scan's own k-d tree, the one registrations
// onto it search, and the 3x3 eigenproblem solved in closed form by Eigen on the calling thread.
// EstimateNormals itself builds a second tree and runs an OpenMP team as large as the machine's
// cores whatever the caller's thread setting; its idle team threads spinning after each scan
// cost dsc loop about 12 % of its CPU. Where the smallest eigenvalue is distinct the normals agree
// with Open3D's to ~1e-9 (up to sign, which point-to-plane ICP and the structure test do not see).
void estimate_normals(O3Cloud& pc, const PointTree& tree, int k) {
  std::vector<Eigen::Index> index(static_cast<std::size_t>(k));
  std::vector<double> d2(static_cast<std::size_t>(k));
  std::vector<int> neighbours;
  pc.normals_.resize(pc.points_.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  for (std::size_t i = 0; i < pc.points_.size(); ++i) {
    nanoflann::KNNResultSet<double, Eigen::Index> found(static_cast<std::size_t>(k));
    found.init(index.data(), d2.data());
    tree.findNeighbors(found, pc.points_[i].data(), nanoflann::SearchParams());
    neighbours.assign(index.begin(), index.begin() + std::ptrdiff_t(found.size()));
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    if (neighbours.size() >= 3) {
      solver.computeDirect(open3d::utility::ComputeCovariance(pc.points_, neighbours));
      const Eigen::Vector3d n = solver.eigenvectors().col(0);
      if (n.allFinite() && n.norm() > 0.0) normal = n.normalized();
    }
    pc.normals_[i] = normal;
  }
}

}  // namespace

PreparedScan prepare_registration(const Scan& s, const RegistrationConfig& c) {
  const OmpThreads threads(c.threads);
  auto impl = std::make_shared<PreparedScan::Impl>();
  O3Cloud& pc = impl->cloud;
  pc.points_.resize(std::size_t(s.cols()));
  for (Eigen::Index i = 0; i < s.cols(); ++i) pc.points_[std::size_t(i)] = s.col(i).cast<double>();
  if (pc.points_.size() > std::size_t(c.neighbours)) estimate_normals(pc, impl->tree(), c.neighbours);
  impl->grid = search_grid(pc, c);
  impl->coarse_voxel = c.coarse_voxel_size;
  if (!pc.points_.empty()) {
    std::vector<double> elevation;
    elevation.reserve(pc.points_.size());
    for (const auto& p : pc.points_) elevation.push_back(std::atan2(p.z(), p.head<2>().norm()));
    std::sort(elevation.begin(), elevation.end());
    const std::size_t n = elevation.size() - 1;
    impl->min_elevation = elevation[n / 100];
    impl->max_elevation = elevation[n - n / 100];
  }
  PreparedScan out;
  out.impl_ = std::move(impl);
  out.neighbours_ = c.neighbours;
  return out;
}

namespace {

// Open3D's PointCloud::VoxelDownSample for points alone (no normals or colours): the average of
// the points in each voxel-sized cube, the cubes indexed from the points' minimum bound less half
// a cube and listed in the order of Open3D's map from a cube's index to its points, the same
// std::unordered_map with the same hash, filled with the same cubes in the same order; so the same
// points, bit for bit, in the same order (test Open3dParity.ScanPreparationIsOpen3dsVoxelAverage).
// The map is searched only for a cube not among the ~1000 met last (a scan's neighbouring points
// mostly share a cube), and the sums are kept in one array, not in the map's nodes.
std::vector<Eigen::Vector3d> voxel_average(const std::vector<Eigen::Vector3d>& points, double voxel) {
  if (points.empty()) return {};
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(voxel) * 0.5;
  const Eigen::Vector3d origin = lo - half;
  if (voxel * double(std::numeric_limits<int>::max()) < ((hi + half) - origin).maxCoeff())
    throw Error("registration: voxel_size " + std::to_string(voxel) + " is too small for the scan's extent",
                Error::Kind::BadInput);
  std::unordered_map<Eigen::Vector3i, int, open3d::utility::hash_eigen<Eigen::Vector3i>> cube_of;
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  // The cubes met lately, direct-mapped by a hash of their index (slot -1: empty).
  struct Recent {
    Eigen::Vector3i key = Eigen::Vector3i::Zero();
    int slot = -1;
  };
  std::vector<Recent> recent(1024);
  for (const auto& p : points) {
    const Eigen::Vector3d r = (p - origin) / voxel;
    const Eigen::Vector3i key(int(std::floor(r(0))), int(std::floor(r(1))), int(std::floor(r(2))));
    Recent& seen = recent[(std::uint32_t(key(0)) * 73856093u ^ std::uint32_t(key(1)) * 19349663u ^
                           std::uint32_t(key(2)) * 83492791u) &
                          1023u];
    if (seen.slot < 0 || seen.key != key) {
      const auto [it, fresh] = cube_of.try_emplace(key, int(sum.size()));
      if (fresh) {
        sum.emplace_back(Eigen::Vector3d::Zero());
        count.push_back(0);
      }
      seen = {key, it->second};
    }
    sum[std::size_t(seen.slot)] += p;
    ++count[std::size_t(seen.slot)];
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(sum.size());
  for (const auto& kv : cube_of) out.push_back(sum[std::size_t(kv.second)] / double(count[std::size_t(kv.second)]));
  return out;
}

}  // namespace

Scan prepare_scan(const dsc::PointCloud& cloud, const RegistrationConfig& c) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(cloud.size());
  const double r0 = c.min_range * c.min_range, r1 = c.max_range * c.max_range;
  for (const auto& p : cloud.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const double r = double(p.x) * p.x + double(p.y) * p.y;
    if (r < r0 || r > r1) continue;
    points.emplace_back(p.x, p.y, p.z);
  }
  const std::vector<Eigen::Vector3d> down = c.voxel_size > 0 ? voxel_average(points, c.voxel_size) : std::move(points);
  Scan s(3, Eigen::Index(down.size()));
  for (std::size_t i = 0; i < down.size(); ++i) s.col(Eigen::Index(i)) = down[i].cast<float>();
  return s;
}

namespace {

// nanoflann result set: the nearest point closer than sqrt(bound), the bound shrinking to the
// nearest found so far (a k = 1 search that prunes every branch beyond the correspondence
// distance from the start). It may start from a known point and its distance (the point's
// nearest in the previous ICP iteration): then only branches nearer than it are searched.
class NearestWithin {
 public:
  explicit NearestWithin(double bound, Eigen::Index index = -1) : worst_(bound), index_(index) {}
  bool full() const { return true; }
  bool addPoint(double d, Eigen::Index i) {
    if (d < worst_) worst_ = d, index_ = i;
    return true;
  }
  double worstDist() const { return worst_; }
  Eigen::Index index() const { return index_; }

 private:
  double worst_;
  Eigen::Index index_;
};

// The correspondences of `moved` (source points already at `pose`) in `target`: each point's
// nearest target point closer than `distance`, with fitness and inlier RMSE as Open3D's
// RegistrationResult has them (fitness over every source point). `nearest` holds each point's
// nearest target point of the previous call (-1: none), as the search's start, and is updated.
o3r::RegistrationResult correspondences(const std::vector<Eigen::Vector3d>& moved, const PreparedScan::Impl& target,
                                        double distance, const Eigen::Matrix4d& pose, std::vector<int>& nearest) {
  o3r::RegistrationResult out(pose);
  const PointTree& tree = target.tree();
  const double bound = distance * distance;
  nearest.resize(moved.size(), -1);
  out.correspondence_set_.reserve(moved.size());
  double error2 = 0.0;
  for (std::size_t i = 0; i < moved.size(); ++i) {
    NearestWithin found(bound);
    if (const int h = nearest[i]; h >= 0) {
      const double d = tree.distance.evalMetric(moved[i].data(), h, 3);  // the search's own metric
      if (d < bound) found = NearestWithin(d, h);
    }
    tree.findNeighbors(found, moved[i].data(), nanoflann::SearchParams());
    nearest[i] = int(found.index());
    if (found.index() < 0) continue;
    error2 += found.worstDist();
    out.correspondence_set_.emplace_back(int(i), int(found.index()));
  }
  if (!out.correspondence_set_.empty()) {
    const double n = double(out.correspondence_set_.size());
    out.fitness_ = n / double(moved.size());
    out.inlier_rmse_ = std::sqrt(error2 / n);
  }
  return out;
}

// `source`'s points (no normals: the estimation reads the target's) moved to `pose`, as Open3D's
// registration moves its copy of the source.
O3Cloud moved_to(const O3Cloud& source, const Eigen::Matrix4d& pose) {
  O3Cloud moved;
  moved.points_ = source.points_;
  if (!pose.isIdentity()) moved.Transform(pose);
  return moved;
}

// Point-to-plane ICP: Open3D's RegistrationICP step for step (its estimation, its stopping rule,
// the same correspondences), on the match scan's k-d tree made once, each point's search
// starting from its nearest point of the iteration before.
o3r::RegistrationResult point_to_plane_icp(const O3Cloud& source, const PreparedScan::Impl& target, double distance,
                                           const Eigen::Matrix4d& initial, const o3r::ICPConvergenceCriteria& crit) {
  const o3r::TransformationEstimationPointToPlane estimation;
  O3Cloud moved = moved_to(source, initial);
  Eigen::Matrix4d pose = initial;
  std::vector<int> nearest;
  o3r::RegistrationResult result = correspondences(moved.points_, target, distance, pose, nearest);
  for (int i = 0; i < crit.max_iteration_; ++i) {
    const Eigen::Matrix4d update = estimation.ComputeTransformation(moved, target.cloud, result.correspondence_set_);
    pose = update * pose;
    moved.Transform(update);
    const o3r::RegistrationResult last = std::move(result);
    result = correspondences(moved.points_, target, distance, pose, nearest);
    if (std::abs(last.fitness_ - result.fitness_) < crit.relative_fitness_ &&
        std::abs(last.inlier_rmse_ - result.inlier_rmse_) < crit.relative_rmse_)
      break;
  }
  return result;
}

// The correspondences of `source` at `pose` (Open3D's EvaluateRegistration on the kept tree).
o3r::RegistrationResult evaluate_at(const O3Cloud& source, const PreparedScan::Impl& target, double distance,
                                    const Eigen::Matrix4d& pose) {
  std::vector<int> nearest;
  return correspondences(moved_to(source, pose).points_, target, distance, pose, nearest);
}

}  // namespace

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

  // The coarse stage's query points (multi-scale: averaged per coarse_voxel_size cube); made
  // here for a scan prepared with another coarse_voxel_size.
  const O3Cloud* src_coarse = src;
  std::shared_ptr<O3Cloud> own_coarse;
  if (c.coarse_voxel_size > 0.0) {
    if (source.impl()->coarse_voxel == c.coarse_voxel_size) src_coarse = &source.impl()->coarse_cloud();
    else src_coarse = (own_coarse = src->VoxelDownSample(c.coarse_voxel_size)).get();
  }
  auto run_on = [&](const O3Cloud& from, double distance, int iterations, const Eigen::Matrix4d& init) {
    const o3r::ICPConvergenceCriteria crit(1e-6, 1e-6, iterations);
    if (c.algorithm == RegistrationConfig::Algorithm::GeneralizedIcp)
      return o3r::RegistrationGeneralizedICP(from, *tgt, distance, init, o3r::TransformationEstimationForGeneralizedICP(),
                                             crit);
    return point_to_plane_icp(from, *target.impl(), distance, init, crit);
  };
  auto run_coarse = [&](int iterations, const Eigen::Matrix4d& init) {
    return run_on(*src_coarse, c.coarse_distance, iterations, init);
  };
  // Fitness over the structure (points whose surface is not horizontal: walls, poles, cars):
  // the ground matches ground anywhere, so it says nothing about the place. Counted over the
  // points that land where the match scan sees (min_range..max_range of its sensor, in x-y).
  const double r0 = c.min_range * c.min_range, r1 = c.max_range * c.max_range;
  const double e0 = target.impl()->min_elevation, e1 = target.impl()->max_elevation;
  auto fitness = [&](const o3r::CorrespondenceSet& corr, const Eigen::Matrix4d& pose) {
    const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = pose.topRightCorner<3, 1>();
    std::vector<char> seen(src->points_.size(), 0);
    std::size_t total = 0;
    for (std::size_t i = 0; i < src->points_.size(); ++i) {
      if (!is_structure(*src, i, c)) continue;
      const Eigen::Vector3d x = R * src->points_[i] + t;
      const double d = x.head<2>().squaredNorm(), e = std::atan2(x.z(), std::sqrt(d));
      seen[i] = d >= r0 && d <= r1 && e >= e0 && e <= e1;
      total += std::size_t(seen[i]);
    }
    std::size_t matched = 0;
    for (const auto& ij : corr) matched += std::size_t(seen[std::size_t(ij(0))]);
    return total ? double(matched) / double(total) : 0.0;
  };
  // The fitness at `pose` (at fine_distance); below `bound` the registration ends there, rejected.
  auto rejected_at = [&](const Eigen::Matrix4d& pose, double bound, double& measured) {
    const auto at = evaluate_at(*src, *target.impl(), c.fine_distance, pose);
    measured = fitness(at.correspondence_set_, pose);
    if (measured >= bound) return false;
    out.pose = pose;
    out.coarse_fitness = out.fitness = measured;
    out.rmse = at.inlier_rmse_;
    out.coarse_rejected = true;
    return true;
  };
  if (c.min_initial_fitness > 0.0 && rejected_at(initial, c.min_initial_fitness, out.initial_fitness)) return out;
  Eigen::Matrix4d start = initial;
  int coarse_left = c.coarse_iterations;
  if (c.min_check_fitness > 0.0 && c.check_iterations > 0 && c.check_iterations < c.coarse_iterations) {
    start = run_coarse(c.check_iterations, initial).transformation_;
    coarse_left -= c.check_iterations;
    if (rejected_at(start, c.min_check_fitness, out.check_fitness)) return out;
  }
  const auto coarse = run_coarse(coarse_left, start);
  double coarse_fitness = 0.0;
  if (rejected_at(coarse.transformation_, c.min_coarse_fitness, coarse_fitness)) return out;
  out.coarse_fitness = coarse_fitness;
  const auto fine = run_on(*src, c.fine_distance, c.fine_iterations, coarse.transformation_);
  out.pose = fine.transformation_;
  out.rmse = fine.inlier_rmse_;
  out.fitness = fitness(fine.correspondence_set_, out.pose);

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
                 sensor_offset(out.pose) <= c.max_offset;
  return out;
}

namespace {

// The search's score of the source points `pts` on target grid `t` turned by `yaw`: for every
// translation (dx, dy) = (x0 + step j, y0 + step r) cells, j, r < n, the sum of the grid values
// under the moved points (each point adds its row of the window). Returns the best (score, dx, dy).
struct Peak {
  double yaw = 0.0;
  int dx = 0, dy = 0;
  unsigned score = 0;
};
// std::lround (halves away from zero) without the library call, for |v| < 2^31 (a search
// point lies within search_radius, inside the grid): v minus its truncation is exact, so the
// same integers.
inline int round_half_away(double v) {
  const int t = static_cast<int>(v);
  const double f = v - double(t);
  return t + int(f >= 0.5) - int(f <= -0.5);  // no branch: the fraction is as likely either way
}

// The cell of search point `p` turned by the yaw (cos cy, sin sy) on grid `t`, false where a
// window of shifts lo..hi cells would leave the grid.
inline bool turned_cell(const Eigen::Vector2d& p, double cy, double sy, const SearchGrid& t, int lo, int hi, int& x,
                        int& y) {
  x = round_half_away((cy * p.x() - sy * p.y()) / t.cell) + t.half;
  y = round_half_away((sy * p.x() + cy * p.y()) / t.cell) + t.half;
  return std::min(x, y) + lo >= 0 && std::max(x, y) + hi < t.side();
}

#ifdef __SSE2__
// The 2-cell-step search of best_translation for windows of at most 16 columns: each row of the
// phase grid read 16 bytes at a time and added to 16-bit sums (a point adds at most 2, so up to
// 32 767 points cannot overflow them). The same sums as the plain loop, bit for bit.
Peak best_translation_sse2(const std::vector<Eigen::Vector2d>& pts, const SearchGrid& t, double yaw, int x0, int y0,
                           int n) {
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  alignas(16) std::uint16_t sums[16 * 16] = {};
  const int lo = std::min(x0, y0), hi = std::max(x0, y0) + 2 * (n - 1);
  const __m128i zero = _mm_setzero_si128();
  const std::size_t ps = std::size_t(t.phase_side);
  for (const Eigen::Vector2d& p : pts) {
    int x = 0, y = 0;
    if (!turned_cell(p, cy, sy, t, lo, hi, x, y)) continue;
    const int gx = x + x0, gy = y + y0;
    const std::uint8_t* g = t.phase[(gy % 2) * 2 + gx % 2].data() + std::size_t(gy / 2) * ps + std::size_t(gx / 2);
    for (int r = 0; r < n; ++r, g += ps) {
      const __m128i row = _mm_loadu_si128(reinterpret_cast<const __m128i*>(g));
      __m128i* a = reinterpret_cast<__m128i*>(sums + 16 * r);
      _mm_store_si128(a, _mm_add_epi16(_mm_load_si128(a), _mm_unpacklo_epi8(row, zero)));
      _mm_store_si128(a + 1, _mm_add_epi16(_mm_load_si128(a + 1), _mm_unpackhi_epi8(row, zero)));
    }
  }
  Peak best{yaw, x0, y0, 0};
  bool first = true;
  for (int r = 0; r < n; ++r)
    for (int j = 0; j < n; ++j)
      if (first || sums[16 * r + j] > best.score) {  // the first maximum in row-major order
        best = {yaw, x0 + 2 * j, y0 + 2 * r, sums[16 * r + j]};
        first = false;
      }
  return best;
}
#endif

Peak best_translation(const std::vector<Eigen::Vector2d>& pts, const SearchGrid& t, double yaw, int x0, int y0, int step,
                      int n, std::vector<std::uint32_t>& acc) {
#ifdef __SSE2__
  if (step == 2 && n <= 16 && pts.size() <= 32767) return best_translation_sse2(pts, t, yaw, x0, y0, n);
#endif
  const int side = t.side();
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  acc.assign(std::size_t(n) * std::size_t(n), 0u);
  const int lo = std::min(x0, y0), hi = std::max(x0, y0) + step * (n - 1);
  for (const Eigen::Vector2d& p : pts) {
    int x = 0, y = 0;
    if (!turned_cell(p, cy, sy, t, lo, hi, x, y)) continue;
    if (step == 2) {  // the phase grid of (x + x0, y + y0)'s parity: contiguous rows
      const int gx = x + x0, gy = y + y0;
      const std::uint8_t* g = t.phase[(gy % 2) * 2 + gx % 2].data();
      const std::size_t ps = std::size_t(t.phase_side);
      for (int r = 0; r < n; ++r) {
        const std::uint8_t* row = g + std::size_t(gy / 2 + r) * ps + std::size_t(gx / 2);
        std::uint32_t* a = acc.data() + std::size_t(r) * std::size_t(n);
        for (int j = 0; j < n; ++j) a[j] += row[j];
      }
      continue;
    }
    for (int r = 0; r < n; ++r) {
      const std::uint8_t* row = t.value.data() + std::size_t(y + y0 + step * r) * std::size_t(side) + std::size_t(x + x0);
      std::uint32_t* a = acc.data() + std::size_t(r) * std::size_t(n);
      for (int j = 0; j < n; ++j) a[j] += row[step * j];
    }
  }
  const auto best = std::size_t(std::max_element(acc.begin(), acc.end()) - acc.begin());
  return {yaw, x0 + step * int(best % std::size_t(n)), y0 + step * int(best / std::size_t(n)), acc[best]};
}

}  // namespace

std::vector<PoseHypothesis> search_initial_poses(const PreparedScan& source, const PreparedScan& target,
                                                 const RegistrationConfig& c) {
  if (source.empty() || target.empty()) return {};
  const SearchGrid& q = source.impl()->grid;
  const SearchGrid& t = target.impl()->grid;
  if (q.cell != c.search_cell || t.cell != c.search_cell)
    throw Error("search_initial_poses: a scan was prepared with another search_cell than the configuration's",
                Error::Kind::BadInput);
  if (q.points.empty() || !(c.search_yaw_step_deg > 0.0)) return {};
  // Coarse: every yaw step, translations every 2 cells within the window (the grid's
  // neighbour cells score half, so a pose a cell off still counts); then each distinct coarse
  // peak refined to single cells and a third of the yaw step.
  const int W = int(std::lround(c.search_window / t.cell)) / 2 * 2;
  const int steps = std::max(1, int(std::lround(360.0 / c.search_yaw_step_deg)));
  const double ystep = 2.0 * M_PI / double(steps);
  std::vector<std::uint32_t> acc;
  std::vector<Peak> peaks;
  for (int k = 0; k < steps; ++k) peaks.push_back(best_translation(q.points, t, ystep * k, -W, -W, 2, W + 1, acc));
  // Best first (ties: the smaller yaw, then the smaller shift: a fixed order), then distinct poses.
  auto by_score = [](const Peak& a, const Peak& b) { return a.score > b.score; };
  std::stable_sort(peaks.begin(), peaks.end(), by_score);
  const int wanted = std::max(1, c.search_hypotheses);
  std::vector<Peak> refined;
  auto distinct = [](const std::vector<Peak>& kept, const Peak& p, double cell) {
    return std::all_of(kept.begin(), kept.end(), [&](const Peak& h) {
      const double dyaw = std::abs(std::remainder(p.yaw - h.yaw, 2.0 * M_PI));
      return dyaw > 10.0 * M_PI / 180.0 || cell * std::hypot(p.dx - h.dx, p.dy - h.dy) > 3.0;
    });
  };
  std::vector<Peak> coarse;
  for (const Peak& p : peaks) {
    if (int(coarse.size()) >= wanted) break;
    if (distinct(coarse, p, t.cell)) coarse.push_back(p);
  }
  for (const Peak& p : coarse) {
    Peak best = p;
    best.score = 0;
    for (int k = -3; k <= 3; ++k) {
      const Peak f = best_translation(q.points, t, p.yaw + ystep * k / 3.0, p.dx - 2, p.dy - 2, 1, 5, acc);
      if (f.score > best.score) best = f;
    }
    refined.push_back(best);
  }
  std::stable_sort(refined.begin(), refined.end(), by_score);
  std::vector<PoseHypothesis> out;
  const double norm = 2.0 * double(q.points.size());
  for (const Peak& p : refined) {
    Eigen::Matrix4d pose = yaw_pose(p.yaw);
    pose(0, 3) = p.dx * t.cell;
    pose(1, 3) = p.dy * t.cell;
    out.push_back({pose, double(p.score) / norm});
  }
  return out;
}

RegistrationResult verify_scans(const PreparedScan& source, const PreparedScan& target, const RegistrationConfig& c) {
  const std::vector<PoseHypothesis> hypotheses = search_initial_poses(source, target, c);
  RegistrationResult out;
  if (hypotheses.empty() || hypotheses[0].score < c.min_search_score) {
    if (!hypotheses.empty()) {
      out.pose = hypotheses[0].pose;
      out.search_score = hypotheses[0].score;
    }
    out.search_rejected = true;
    return out;
  }
  std::optional<RegistrationResult> first;
  int tried = 0;
  for (const PoseHypothesis& h : hypotheses) {
    if (h.score < c.min_search_score) break;
    RegistrationResult r = register_scans(source, target, h.pose, c);
    r.search_score = h.score;
    r.hypotheses = ++tried;
    if (r.accepted) return r;
    if (!first) first = r;
  }
  if (c.global_registration && source.size() >= 10 && target.size() >= 10) {
    // One more initial pose from FPFH feature matching; RANSAC draws from Open3D's global
    // generator, seeded the same for every pair (results depend on the pair alone).
    open3d::utility::random::Seed(0);
    const O3Cloud& src = source.impl()->cloud;
    const O3Cloud& tgt = target.impl()->cloud;
    const OmpThreads threads(c.threads);
    const o3r::CorrespondenceCheckerBasedOnEdgeLength by_length(0.9);
    const o3r::CorrespondenceCheckerBasedOnDistance by_distance(1.5);
    const std::vector<std::reference_wrapper<const o3r::CorrespondenceChecker>> checks{by_length, by_distance};
    const auto g = o3r::RegistrationRANSACBasedOnFeatureMatching(
        src, tgt, source.impl()->features(), target.impl()->features(), true, 1.5,
        o3r::TransformationEstimationPointToPoint(false), 3, checks, o3r::RANSACConvergenceCriteria(100000, 0.999));
    RegistrationResult r = register_scans(source, target, g.transformation_, c);
    r.search_score = first->search_score;
    r.hypotheses = ++tried;
    r.global = true;
    if (r.accepted) return r;
  }
  first->hypotheses = tried;
  return *first;
}

#endif  // DSC_HAVE_OPEN3D

}  // namespace dsc
