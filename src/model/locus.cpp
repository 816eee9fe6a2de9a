// Locus's stages around its segment descriptor (include/dsc/locus.hpp), written from the paper
// and the behaviour of its public code (csiro-robotics/locus): spatial and temporal pooling,
// second-order pooling with the power Euclidean transform. Ground removal and clustering follow
// SegMap's pipeline in spirit (a height test and exact Euclidean clustering); docs/baselines.md.
#include "dsc/locus.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <tuple>
#include <unordered_map>

#include <Eigen/SVD>

#include "dsc/error.hpp"

namespace dsc::locus {

namespace {

using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t>;

std::int64_t cell_of(float v, double size) { return static_cast<std::int64_t>(std::floor(v / size)); }

std::uint64_t hash_key(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<std::uint64_t>(x) * 73856093u) ^ (static_cast<std::uint64_t>(y) * 19349669u) ^
         (static_cast<std::uint64_t>(z) * 83492791u);
}

bool usable(const Point& p, double max_range) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         static_cast<double>(p.x) * p.x + static_cast<double>(p.y) * p.y <= max_range * max_range;
}

int find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// Softmax of -beta * distances (shifted by the smallest for stability).
std::vector<float> softmax_weights(const std::vector<float>& dist, double beta) {
  std::vector<float> w(dist.size());
  if (dist.empty()) return w;
  const float lo = *std::min_element(dist.begin(), dist.end());
  double sum = 0;
  for (std::size_t i = 0; i < dist.size(); ++i) sum += w[i] = static_cast<float>(std::exp(-beta * (dist[i] - lo)));
  for (auto& v : w) v = static_cast<float>(v / sum);
  return w;
}

}  // namespace

void SegmentationConfig::validate() const {
  if (!(max_range > 0) || !(ground_cell > 0) || !(ground_height >= 0) || !(voxel > 0) || !(tolerance > 0) ||
      min_voxels < 1 || max_voxels < min_voxels)
    throw Error("locus::SegmentationConfig: max_range, ground_cell, voxel and tolerance must be > 0, ground_height "
                ">= 0, 1 <= min_voxels <= max_voxels");
}

std::vector<bool> ground_mask(const PointCloud& cloud, const SegmentationConfig& config) {
  config.validate();
  std::unordered_map<std::uint64_t, float> lowest;
  auto key = [&](const Point& p) { return hash_key(cell_of(p.x, config.ground_cell), cell_of(p.y, config.ground_cell), 0); };
  for (const Point& p : cloud.points) {
    if (!usable(p, config.max_range)) continue;
    const auto [it, fresh] = lowest.try_emplace(key(p), p.z);
    if (!fresh) it->second = std::min(it->second, p.z);
  }
  std::vector<bool> ground(cloud.size(), false);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point& p = cloud.points[i];
    if (usable(p, config.max_range)) ground[i] = p.z - lowest.at(key(p)) < config.ground_height;
  }
  return ground;
}

std::vector<int> euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance) {
  if (!(tolerance > 0)) throw Error("locus::euclidean_clusters: tolerance must be > 0");
  const int n = static_cast<int>(points.size());
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  std::vector<std::array<std::int64_t, 3>> cells(points.size());
  for (int i = 0; i < n; ++i) {
    cells[i] = {cell_of(points[i].x(), tolerance), cell_of(points[i].y(), tolerance), cell_of(points[i].z(), tolerance)};
    grid[hash_key(cells[i][0], cells[i][1], cells[i][2])].push_back(i);
  }
  std::vector<int> parent(points.size());
  std::iota(parent.begin(), parent.end(), 0);
  const float tol2 = static_cast<float>(tolerance * tolerance);
  for (int i = 0; i < n; ++i)
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(hash_key(cells[i][0] + dx, cells[i][1] + dy, cells[i][2] + dz));
          if (it == grid.end()) continue;
          for (const int j : it->second) {
            if (j <= i || (points[i] - points[j]).squaredNorm() > tol2) continue;
            const int a = find(parent, i), b = find(parent, j);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
          }
        }
  std::vector<int> id(points.size(), -1), label(points.size());
  int next = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find(parent, i);
    if (id[r] < 0) id[r] = next++;
    label[i] = id[r];
  }
  return label;
}

std::vector<Segment> segment_cloud(const PointCloud& cloud, const SegmentationConfig& config) {
  const auto ground = ground_mask(cloud, config);
  std::map<Key, std::pair<Eigen::Vector3d, int>> voxels;  // ordered: the result ignores point order
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point& p = cloud.points[i];
    if (ground[i] || !usable(p, config.max_range)) continue;
    auto& v = voxels[Key{cell_of(p.x, config.voxel), cell_of(p.y, config.voxel), cell_of(p.z, config.voxel)}];
    if (v.second == 0) v.first.setZero();
    v.first += Eigen::Vector3d(p.x, p.y, p.z);
    ++v.second;
  }
  std::vector<Eigen::Vector3f> centres;
  centres.reserve(voxels.size());
  for (const auto& [k, v] : voxels) centres.push_back((v.first / v.second).cast<float>());
  const auto label = euclidean_clusters(centres, config.tolerance);
  const int clusters = label.empty() ? 0 : *std::max_element(label.begin(), label.end()) + 1;
  std::vector<Segment> all(static_cast<std::size_t>(clusters));
  for (std::size_t i = 0; i < centres.size(); ++i) all[label[i]].points.push_back(centres[i]);
  std::vector<Segment> out;
  for (auto& s : all) {
    const int size = static_cast<int>(s.points.size());
    if (size < config.min_voxels || size > config.max_voxels) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& p : s.points) sum += p.cast<double>();
    s.centroid = (sum / size).cast<float>();
    out.push_back(std::move(s));
  }
  return out;
}

Features spatial_pool(const Features& features, const std::vector<Eigen::Vector3f>& centroids, int k, double beta) {
  const auto n = static_cast<int>(features.rows());
  if (static_cast<int>(centroids.size()) != n) throw Error("locus::spatial_pool: one centroid per feature row needed");
  if (k < 1 || n <= k)
    throw Error("locus::spatial_pool: " + std::to_string(n) + " segments, more than k = " + std::to_string(k) +
                " needed");
  Features out = Features::Zero(n, features.cols());
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::iota(order.begin(), order.end(), 0);
    order.erase(order.begin() + i);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return (centroids[a] - centroids[i]).squaredNorm() < (centroids[b] - centroids[i]).squaredNorm();
    });
    std::vector<float> dist(static_cast<std::size_t>(k));
    for (int j = 0; j < k; ++j) dist[j] = (features.row(i) - features.row(order[j])).norm();
    const auto w = softmax_weights(dist, beta);
    for (int j = 0; j < k; ++j) out.row(i) += w[j] * features.row(order[j]);
    order.resize(static_cast<std::size_t>(n));
  }
  return out;
}

Features temporal_pool(const Features& features, const std::vector<Features>& past,
                       const std::vector<std::vector<int>>& links, double beta) {
  if (past.size() != links.size()) throw Error("locus::temporal_pool: one link list per past frame needed");
  Features out = features;
  for (Eigen::Index s = 0; s < features.rows(); ++s) {
    std::vector<Eigen::Index> rows;
    std::vector<float> dist;
    std::vector<std::size_t> frame;
    Eigen::Index seg = s;
    for (std::size_t n = 0; n < past.size(); ++n) {
      if (seg >= static_cast<Eigen::Index>(links[n].size()))
        throw Error("locus::temporal_pool: link list " + std::to_string(n) + " is too short");
      const int next = links[n][static_cast<std::size_t>(seg)];
      if (next < 0) break;
      if (next >= past[n].rows() || past[n].cols() != features.cols())
        throw Error("locus::temporal_pool: a link points outside past frame " + std::to_string(n));
      seg = next;
      rows.push_back(seg);
      frame.push_back(n);
      dist.push_back((features.row(s) - past[n].row(seg)).norm());
    }
    const auto w = softmax_weights(dist, beta);
    for (std::size_t p = 0; p < rows.size(); ++p) out.row(s) += w[p] * past[frame[p]].row(rows[p]);
  }
  return out;
}

std::vector<int> match_previous(const Features& features, const std::vector<Eigen::Vector3f>& centroids,
                                const Features& previous_features,
                                const std::vector<Eigen::Vector3f>& previous_centroids,
                                const Eigen::Isometry3f& current_to_previous, int feature_k, double radius) {
  if (static_cast<Eigen::Index>(centroids.size()) != features.rows() ||
      static_cast<Eigen::Index>(previous_centroids.size()) != previous_features.rows() ||
      (previous_features.rows() > 0 && previous_features.cols() != features.cols()) || feature_k < 1)
    throw Error("locus::match_previous: one centroid per feature row, equal feature sizes and feature_k >= 1 needed");
  const auto m = static_cast<int>(previous_features.rows());
  std::vector<int> out(centroids.size(), -1);
  std::vector<int> order(static_cast<std::size_t>(m));
  std::vector<float> fd(static_cast<std::size_t>(m));
  for (std::size_t s = 0; s < centroids.size(); ++s) {
    for (int j = 0; j < m; ++j) fd[j] = (features.row(static_cast<Eigen::Index>(s)) - previous_features.row(j)).norm();
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fd[a] < fd[b]; });
    const Eigen::Vector3f c = current_to_previous * centroids[s];
    float best_c = std::numeric_limits<float>::infinity();
    for (int q = 0; q < std::min(feature_k, m); ++q) {
      const int j = order[q];
      const float cd = (previous_centroids[j] - c).norm();
      if (cd <= radius && cd < best_c) {  // ties keep the earlier: nearer feature, lower index
        best_c = cd;
        out[s] = j;
      }
    }
  }
  return out;
}

void TemporalConfig::validate() const {
  if (frames < 0 || frames > 100) throw Error("locus temporal config: frames must be in [0, 100]");
  if (feature_k < 1 || feature_k > 1000) throw Error("locus temporal config: feature_k must be in [1, 1000]");
  if (!(radius > 0) || !std::isfinite(radius)) throw Error("locus temporal config: radius must be > 0");
  if (min_segments < 0) throw Error("locus temporal config: min_segments must be >= 0");
}

std::vector<std::vector<int>> temporal_links(const FrameSegments& current, const std::vector<FrameSegments>& past,
                                             const std::vector<Eigen::Isometry3f>& past_poses,
                                             const TemporalConfig& config) {
  config.validate();
  if (past.size() != past_poses.size()) throw Error("locus::temporal_links: one pose per past frame needed");
  std::vector<std::vector<int>> links;
  const FrameSegments* from = &current;
  Eigen::Isometry3f from_pose = Eigen::Isometry3f::Identity();  // `from`'s pose in the current frame
  for (std::size_t n = 0; n < past.size(); ++n) {
    const FrameSegments& to = past[n];
    const auto size = [](const FrameSegments& f) { return static_cast<int>(f.features.rows()); };
    if (size(*from) < config.min_segments || size(to) < config.min_segments)
      links.emplace_back(from->centroids.size(), -1);
    else
      links.push_back(match_previous(from->features, from->centroids, to.features, to.centroids,
                                     past_poses[n].inverse() * from_pose, config.feature_k, config.radius));
    from = &to;
    from_pose = past_poses[n];
  }
  return links;
}

Eigen::MatrixXf second_order_pool(const Features& f, const Features& g) {
  if (f.rows() != g.rows() || f.rows() == 0)
    throw Error("locus::second_order_pool: f and g need the same, non-zero number of rows");
  Eigen::MatrixXf m = f.row(0).transpose() * g.row(0);
  for (Eigen::Index i = 1; i < f.rows(); ++i) m = m.cwiseMax(f.row(i).transpose() * g.row(i));
  return m;
}

Eigen::MatrixXf power_euclidean(const Eigen::MatrixXf& m, double alpha) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m.cast<double>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues().array().pow(alpha);
  return (svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose()).cast<float>();
}

std::vector<float> global_descriptor(const Features& f, const Features& g, double alpha) {
  Eigen::MatrixXf m = power_euclidean(second_order_pool(f, g), alpha);
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    if (const float n = m.row(r).norm(); n > 0) m.row(r) /= n;
  if (const float n = m.norm(); n > 0) m /= n;
  std::vector<float> out(static_cast<std::size_t>(m.size()));
  Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(out.data(), m.rows(), m.cols()) = m;
  return out;
}

}  // namespace dsc::locus
