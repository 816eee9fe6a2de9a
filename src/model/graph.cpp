#include "graph.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <nanoflann.hpp>

#include "dsc/error.hpp"

namespace dsc {

const char* to_string(EigenTransform t) {
  switch (t) {
    case EigenTransform::Raw: return "raw";
    case EigenTransform::Log: return "log";
    case EigenTransform::Ratios: return "ratios";
  }
  return "?";
}

EigenTransform eigen_transform_from_string(const std::string& s) {
  if (s == "raw") return EigenTransform::Raw;
  if (s == "log") return EigenTransform::Log;
  if (s == "ratios") return EigenTransform::Ratios;
  throw Error("network config: unknown eigen_transform '" + s + "' (raw, log or ratios)");
}

const char* to_string(EdgeFrame f) {
  switch (f) {
    case EdgeFrame::Sensor: return "sensor";
    case EdgeFrame::Polar: return "polar";
  }
  return "?";
}

EdgeFrame edge_frame_from_string(const std::string& s) {
  if (s == "sensor") return EdgeFrame::Sensor;
  if (s == "polar") return EdgeFrame::Polar;
  throw Error("network config: unknown euclidean_frame '" + s + "' (sensor or polar)");
}

void NetworkConfig::validate() const {
  features.segmentation.validate();
  if (features.min_points < 3)
    throw Error("network config: features.min_points must be at least 3 (covariance rank), got " +
                std::to_string(features.min_points));
  if (k_euclidean < 1 || k_eigen < 1)
    throw Error("network config: k_euclidean and k_eigen must be at least 1");
  if (euclidean_widths.empty() || eigen_widths.empty())
    throw Error("network config: each branch needs at least one EdgeConv layer");
  for (int w : euclidean_widths)
    if (w < 1) throw Error("network config: euclidean_widths must be positive");
  for (int w : eigen_widths)
    if (w < 1) throw Error("network config: eigen_widths must be positive");
  if (netvlad_clusters < 1) throw Error("network config: netvlad_clusters must be positive");
  if (output_dim < 1) throw Error("network config: output_dim must be positive");
  if (!(leaky_relu_slope >= 0.f && leaky_relu_slope < 1.f))
    throw Error("network config: leaky_relu_slope must be in [0, 1) (monotone activation)");
  if (!(eigen_log_epsilon > 0.f)) throw Error("network config: eigen_log_epsilon must be positive");
  if (layout_sectors < 0 || layout_rings < 0 || (layout_sectors > 0) != (layout_rings > 0))
    throw Error("network config: layout_sectors and layout_rings must both be 0 (off) or both positive");
  if (has_layout() && layout_width < 1) throw Error("network config: layout_width must be positive");
  if (!(signature_weight >= 0.f && signature_weight <= kMaxSignatureWeight))
    throw Error("network config: signature_weight must be in [0, " + std::to_string(int(kMaxSignatureWeight)) + "]");
  if (!(loop_threshold > 0.f && (loop_threshold <= kMaxLoopThreshold || std::isinf(loop_threshold))))
    throw Error("network config: loop_threshold must be in (0, " + std::to_string(int(kMaxLoopThreshold)) +
                "] (absent: no verification gate)");
  if (!(max_height_unit >= 0.f) || !std::isfinite(max_height_unit))
    throw Error("network config: max_height_unit must be 0 (off) or a positive number of metres");
  if (!(max_height_elevation_deg >= 0.f && max_height_elevation_deg < 90.f))
    throw Error("network config: max_height_elevation_deg must be in [0, 90) degrees (0: off)");
}

int NetworkConfig::node_feature_dim() const { return euclidean_widths.back() + eigen_widths.back(); }

int NetworkConfig::fc_input_dim() const {
  return netvlad_clusters * node_feature_dim() + layout_output_dim();
}

int NetworkConfig::layout_output_dim() const {
  if (!has_layout()) return 0;
  if (!fourier_readout()) return layout_cells() * layout_width;
  return ((layout_sectors / 2 + 1) * layout_rings + 2 * phase_frequencies() * (layout_rings - 1)) * layout_width;
}

const char* to_string(LayoutReadout r) {
  switch (r) {
    case LayoutReadout::Fourier: return "fourier";
    case LayoutReadout::FourierPhase: return "fourier-phase";
    case LayoutReadout::Grid: break;
  }
  return "grid";
}

LayoutReadout layout_readout_from_string(const std::string& s) {
  if (s == "grid") return LayoutReadout::Grid;
  if (s == "fourier") return LayoutReadout::Fourier;
  if (s == "fourier-phase") return LayoutReadout::FourierPhase;
  throw Error("network config: unknown layout_readout '" + s + "' (grid, fourier or fourier-phase)");
}

}  // namespace dsc

namespace dsc::model {

void transform_eigenvalues(const float* l, EigenTransform t, float eps, float* out) {
  switch (t) {
    case EigenTransform::Raw:
      out[0] = l[0];
      out[1] = l[1];
      out[2] = l[2];
      return;
    case EigenTransform::Log:
      out[0] = std::log(l[0] + eps);
      out[1] = std::log(l[1] + eps);
      out[2] = std::log(l[2] + eps);
      return;
    case EigenTransform::Ratios:
      if (!(l[0] > 0.f)) {
        out[0] = out[1] = out[2] = 0.f;
        return;
      }
      out[0] = (l[0] - l[1]) / l[0];
      out[1] = (l[1] - l[2]) / l[0];
      out[2] = l[2] / l[0];
      return;
  }
}

namespace {

struct Points3 {
  const float* p;
  std::size_t n;
  std::size_t kdtree_get_point_count() const { return n; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return p[3 * i + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

// Leaf size of the kd-trees: 24 was 3-8 % faster than nanoflann's default 10 on the ~600 nodes
// of a KITTI scan (k = 8..16).
constexpr std::size_t kLeafSize = 24;

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Points3>, Points3, 3,
                                                 std::uint32_t>;

}  // namespace

namespace {

void check_points(const std::vector<float>& points, int n, int k) {
  if (k < 1) throw Error("knn_graph: k must be positive", Error::Kind::Internal);
  if (n < 0 || points.size() != static_cast<std::size_t>(n) * 3)
    throw Error("knn_graph: points must hold n x 3 floats", Error::Kind::Internal);
  for (float v : points)
    if (!std::isfinite(v)) throw Error("knn_graph: non-finite node feature", Error::Kind::Internal);
}

// Row i of the output from the `found` nearest (nearest first, self usually among them): the
// node itself first, then the others in order (an exact duplicate position may come before the
// node itself), padded with the last one (a repeated neighbour leaves a max unchanged).
template <class Index>
void write_row(int i, const Index* idx, std::size_t found, int k, std::int32_t* row) {
  int m = 0;
  row[m++] = i;
  for (std::size_t r = 0; r < found && m < k; ++r)
    if (static_cast<int>(idx[r]) != i) row[m++] = static_cast<std::int32_t>(idx[r]);
  const std::int32_t last = row[m - 1];
  while (m < k) row[m++] = last;
}

}  // namespace

std::vector<std::int32_t> knn_graph(const std::vector<float>& points, int n, int k) {
  check_points(points, n, k);
  std::vector<std::int32_t> out(static_cast<std::size_t>(n) * static_cast<std::size_t>(k));
  if (n == 0) return out;
  const Points3 cloud{points.data(), static_cast<std::size_t>(n)};
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  const std::size_t want = static_cast<std::size_t>(std::min(k, n));
  std::vector<std::uint32_t> idx(want);
  std::vector<float> dist(want);
  for (int i = 0; i < n; ++i) {
    const std::size_t found = tree.knnSearch(&points[3 * static_cast<std::size_t>(i)], want, idx.data(), dist.data());
    write_row(i, idx.data(), found, k, &out[static_cast<std::size_t>(i) * static_cast<std::size_t>(k)]);
  }
  return out;
}

int layout_cell(float x, float y, const NetworkConfig& config) {
  constexpr double kTwoPi = 6.283185307179586476925;
  const int S = config.layout_sectors, R = config.layout_rings;
  double a = std::atan2(static_cast<double>(y), static_cast<double>(x));
  const double r = std::hypot(static_cast<double>(x), static_cast<double>(y));
  // Before any cast to int: converting a NaN or infinity is undefined behaviour.
  if (!std::isfinite(a) || !std::isfinite(r))
    throw Error("layout_cell: non-finite centroid", Error::Kind::Internal);
  if (a < 0) a += kTwoPi;
  const int sector = std::min(static_cast<int>(a / kTwoPi * S), S - 1);
  const int ring = std::min(static_cast<int>(r * R), R - 1);
  return sector * R + ring;
}

GraphInput build_graph(const SegmentFeatures& f, const NetworkConfig& config, StageClock* clock) {
  const auto& seg = config.features.segmentation;
  if (f.num_sectors != seg.num_sectors || f.num_rings != seg.num_rings)
    throw Error("dsc: segment features are " + std::to_string(f.num_sectors) + " x " +
                std::to_string(f.num_rings) + " but the network expects " + std::to_string(seg.num_sectors) +
                " x " + std::to_string(seg.num_rings));
  const std::size_t S = static_cast<std::size_t>(f.num_segments());
  if (f.centroids.size() != 3 * S || f.eigenvalues.size() != 3 * S || f.mask.size() != S)
    throw Error("dsc: segment features have inconsistent sizes");
  const bool height = config.has_max_height();
  if (height && f.max_z.size() != S) throw Error("dsc: segment features have no max_z (the network reads heights)");

  GraphInput g;
  g.k_euclidean = config.k_euclidean;
  g.k_eigen = config.k_eigen;
  g.segment.reserve(S);
  for (std::size_t s = 0; s < S; ++s)
    if (f.mask[s]) g.segment.push_back(static_cast<std::int32_t>(s));
  g.num_nodes = static_cast<int>(g.segment.size());
  const std::size_t n = g.segment.size();
  g.euclidean.resize(3 * n);
  g.eigen.resize(3 * n);
  if (height) g.height.resize(n);
  const float inv_range = static_cast<float>(1.0 / seg.max_range);
  const float inv_unit = height ? 1.f / config.max_height_unit : 0.f;
  const double cap_slope =
      config.max_height_elevation_deg > 0.f ? std::tan(config.max_height_elevation_deg * 3.14159265358979323846 / 180.0) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t s = static_cast<std::size_t>(g.segment[i]);
    for (int d = 0; d < 3; ++d) g.euclidean[3 * i + d] = f.centroids[3 * s + d] * inv_range;
    if (height) {
      float z = f.max_z[s];
      if (cap_slope > 0.0)
        z = std::min(z, static_cast<float>(std::hypot(f.centroids[3 * s], f.centroids[3 * s + 1]) * cap_slope));
      g.height[i] = z * inv_unit;
    }
    transform_eigenvalues(&f.eigenvalues[3 * s], config.eigen_transform, config.eigen_log_epsilon, &g.eigen[3 * i]);
  }
  lap(clock, "node features");
  g.knn_euclidean = knn_graph(g.euclidean, g.num_nodes, g.k_euclidean);
  lap(clock, "knn euclidean");
  g.knn_eigen = knn_graph(g.eigen, g.num_nodes, g.k_eigen);
  lap(clock, "knn eigen");
  return g;
}

}  // namespace dsc::model
