// Locus-SP as a Method: segments, each segment's voxel grid in its own frame, the segment network
// (plain loops: no LibTorch needed for inference), spatial pooling, second-order pooling. The
// model file is the tensor container of every model file here (tensor_file.hpp).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "dsc/atomic_file.hpp"
#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/locus.hpp"
#include "dsc/resources.hpp"
#include "dsc/splitmix64.hpp"
#include "tensor_file.hpp"

namespace dsc::locus {

namespace {

constexpr model::TensorFileFormat kFormat{{'D', 'S', 'C', 'L', 'O', 'C', 'U', 'S'}, LocusConfig::kFormatVersion,
                                          "Locus model file"};

nlohmann::json to_json(const LocusConfig& c) {
  const auto& s = c.segmentation;
  return {{"max_range", s.max_range},   {"ground_cell", s.ground_cell}, {"ground_height", s.ground_height},
          {"voxel", s.voxel},           {"tolerance", s.tolerance},     {"min_voxels", s.min_voxels},
          {"max_voxels", s.max_voxels}, {"grid_x", c.grid_x},           {"grid_y", c.grid_y},
          {"grid_z", c.grid_z},         {"min_cell", c.min_cell},       {"conv1", c.conv1},
          {"conv2", c.conv2},           {"hidden", c.hidden},           {"feature_dim", c.feature_dim},
          {"spatial_k", c.spatial_k},   {"pooling_beta", c.pooling_beta}, {"power_alpha", c.power_alpha}};
}

LocusConfig from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("locus config: not a JSON object");
  const auto num = [&](const char* key) {
    const auto& v = j.at(key);
    if (!v.is_number()) throw Error(std::string("locus config: ") + key + " is not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::abs(d) > 1e6) throw Error(std::string("locus config: ") + key + " out of range");
    return d;
  };
  const auto integer = [&](const char* key) {
    const auto& v = j.at(key);
    if (!v.is_number_integer() || std::llabs(v.get<std::int64_t>()) > 1000000)
      throw Error(std::string("locus config: ") + key + " is not an integer in range");
    return v.get<int>();
  };
  LocusConfig c;
  auto& s = c.segmentation;
  s.max_range = num("max_range");
  s.ground_cell = num("ground_cell");
  s.ground_height = num("ground_height");
  s.voxel = num("voxel");
  s.tolerance = num("tolerance");
  s.min_voxels = integer("min_voxels");
  s.max_voxels = integer("max_voxels");
  c.grid_x = integer("grid_x");
  c.grid_y = integer("grid_y");
  c.grid_z = integer("grid_z");
  c.min_cell = num("min_cell");
  c.conv1 = integer("conv1");
  c.conv2 = integer("conv2");
  c.hidden = integer("hidden");
  c.feature_dim = integer("feature_dim");
  c.spatial_k = integer("spatial_k");
  c.pooling_beta = num("pooling_beta");
  c.power_alpha = num("power_alpha");
  c.validate();
  return c;
}

// 3x3x3 convolution, padding 1, + bias, ReLU: in [cin][Z][Y][X] -> out [cout][Z][Y][X].
std::vector<float> conv_relu(const std::vector<float>& in, int cin, int Z, int Y, int X, const LocusTensor& w,
                             const LocusTensor& b) {
  const int cout = static_cast<int>(w.shape[0]);
  const std::size_t plane = static_cast<std::size_t>(Z) * Y * X;
  std::vector<float> out(static_cast<std::size_t>(cout) * plane);
  for (int o = 0; o < cout; ++o) {
    float* dst = out.data() + o * plane;
    std::fill(dst, dst + plane, b.data[o]);
    for (int i = 0; i < cin; ++i) {
      const float* src = in.data() + i * plane;
      const float* k = w.data.data() + (static_cast<std::size_t>(o) * cin + i) * 27;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const float kv = k[(dz + 1) * 9 + (dy + 1) * 3 + (dx + 1)];
            if (kv == 0.f) continue;
            for (int z = std::max(0, -dz); z < std::min(Z, Z - dz); ++z)
              for (int y = std::max(0, -dy); y < std::min(Y, Y - dy); ++y) {
                float* row = dst + (static_cast<std::size_t>(z) * Y + y) * X;
                const float* srow = src + (static_cast<std::size_t>(z + dz) * Y + (y + dy)) * X + dx;
                for (int x = std::max(0, -dx); x < std::min(X, X - dx); ++x) row[x] += kv * srow[x];
              }
          }
    }
    for (std::size_t q = 0; q < plane; ++q) dst[q] = std::max(dst[q], 0.f);
  }
  return out;
}

// 2x2x2 max pooling of [c][Z][Y][X] (even sizes).
std::vector<float> max_pool(const std::vector<float>& in, int c, int Z, int Y, int X) {
  const int z2 = Z / 2, y2 = Y / 2, x2 = X / 2;
  std::vector<float> out(static_cast<std::size_t>(c) * z2 * y2 * x2);
  for (int k = 0; k < c; ++k)
    for (int z = 0; z < z2; ++z)
      for (int y = 0; y < y2; ++y)
        for (int x = 0; x < x2; ++x) {
          float m = -std::numeric_limits<float>::infinity();
          for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b)
              for (int d = 0; d < 2; ++d)
                m = std::max(m, in[((static_cast<std::size_t>(k) * Z + 2 * z + a) * Y + 2 * y + b) * X + 2 * x + d]);
          out[((static_cast<std::size_t>(k) * z2 + z) * y2 + y) * x2 + x] = m;
        }
  return out;
}

// y = W x + b (W rows x cols), optionally ReLU.
std::vector<float> dense(const std::vector<float>& x, const LocusTensor& w, const LocusTensor& b, bool relu) {
  const auto rows = static_cast<std::size_t>(w.shape[0]), cols = static_cast<std::size_t>(w.shape[1]);
  std::vector<float> y(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    float s = b.data[r];
    const float* wr = w.data.data() + r * cols;
    for (std::size_t c = 0; c < cols; ++c) s += wr[c] * x[c];
    y[r] = relu ? std::max(s, 0.f) : s;
  }
  return y;
}

}  // namespace

void LocusConfig::validate() const {
  segmentation.validate();
  const auto bad = [](int v, int lo, int hi) { return v < lo || v > hi; };
  if (bad(grid_x, 4, 64) || bad(grid_y, 4, 64) || bad(grid_z, 4, 64) || grid_x % 4 || grid_y % 4 || grid_z % 4)
    throw Error("locus config: grid_x, grid_y and grid_z must be multiples of 4 in [4, 64]");
  if (!(min_cell > 0)) throw Error("locus config: min_cell must be > 0");
  if (bad(conv1, 1, 256) || bad(conv2, 1, 256) || bad(hidden, 1, 4096) || bad(feature_dim, 1, 256))
    throw Error("locus config: conv1, conv2 in [1, 256], hidden in [1, 4096], feature_dim in [1, 256]");
  if (bad(spatial_k, 1, 100) || !(pooling_beta >= 0) || !(power_alpha > 0) || power_alpha > 1)
    throw Error("locus config: spatial_k in [1, 100], pooling_beta >= 0, power_alpha in (0, 1]");
}

SegmentInput segment_input(const Segment& segment, const LocusConfig& config) {
  SegmentInput in;
  const int GX = config.grid_x, GY = config.grid_y, GZ = config.grid_z;
  in.grid.assign(static_cast<std::size_t>(GX) * GY * GZ, 0.f);
  const auto& pts = segment.points;
  if (pts.empty()) return in;
  // Principal horizontal axis of the centred points.
  double mx = 0, my = 0;
  for (const auto& p : pts) mx += p.x(), my += p.y();
  mx /= static_cast<double>(pts.size());
  my /= static_cast<double>(pts.size());
  double cxx = 0, cxy = 0, cyy = 0;
  for (const auto& p : pts) {
    const double dx = p.x() - mx, dy = p.y() - my;
    cxx += dx * dx, cxy += dx * dy, cyy += dy * dy;
  }
  const double theta = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  double ex = std::cos(theta), ey = std::sin(theta);
  double m3 = 0;
  for (const auto& p : pts) m3 += std::pow((p.x() - mx) * ex + (p.y() - my) * ey, 3);
  if (m3 < 0) ex = -ex, ey = -ey;
  std::vector<std::array<double, 3>> local(pts.size());
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double dx = pts[i].x() - mx, dy = pts[i].y() - my;
    local[i] = {dx * ex + dy * ey, -dx * ey + dy * ex, static_cast<double>(pts[i].z())};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], local[i][a]), hi[a] = std::max(hi[a], local[i][a]);
  }
  const int g[3] = {GX, GY, GZ};
  double cell[3], origin[3];
  for (int a = 0; a < 3; ++a) {
    in.extent[a] = static_cast<float>(hi[a] - lo[a]);
    cell[a] = std::max(config.min_cell, (hi[a] - lo[a]) / g[a] * (1 + 1e-9));
    // x, y centred in the grid; z from the lowest point up.
    origin[a] = a < 2 ? 0.5 * (lo[a] + hi[a]) - 0.5 * g[a] * cell[a] : lo[a];
  }
  for (const auto& q : local) {
    int idx[3];
    for (int a = 0; a < 3; ++a)
      idx[a] = std::clamp(static_cast<int>(std::floor((q[a] - origin[a]) / cell[a])), 0, g[a] - 1);
    in.grid[(static_cast<std::size_t>(idx[2]) * GY + idx[1]) * GX + idx[0]] = 1.f;
  }
  return in;
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> locus_tensor_shapes(const LocusConfig& c) {
  return {{"conv1.weight", {c.conv1, 1, 3, 3, 3}},
          {"conv1.bias", {c.conv1}},
          {"conv2.weight", {c.conv2, c.conv1, 3, 3, 3}},
          {"conv2.bias", {c.conv2}},
          {"fc1.weight", {c.hidden, c.flat_size()}},
          {"fc1.bias", {c.hidden}},
          {"fc2.weight", {c.feature_dim, c.hidden}},
          {"fc2.bias", {c.feature_dim}}};
}

LocusMethod::LocusMethod(LocusConfig config, std::vector<LocusTensor> tensors)
    : config_(std::move(config)), tensors_(std::move(tensors)) {
  config_.validate();
  model::check_tensors("locus model", locus_tensor_shapes(config_), tensors_);
}

LocusMethod LocusMethod::random_init(std::uint64_t seed, const LocusConfig& config) {
  config.validate();
  SplitMix64 rng(seed);
  std::vector<LocusTensor> t;
  for (const auto& [name, shape] : locus_tensor_shapes(config)) {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    LocusTensor x{name, shape, std::vector<float>(static_cast<std::size_t>(n), 0.f)};
    if (shape.size() > 1) {  // He-uniform over the fan-in
      const std::int64_t fan_in = n / shape[0];
      const double bound = std::sqrt(6.0 / static_cast<double>(fan_in));
      for (auto& v : x.data) v = static_cast<float>((2 * rng.uniform() - 1) * bound);
    }
    t.push_back(std::move(x));
  }
  return LocusMethod(config, std::move(t));
}

LocusMethod LocusMethod::load(const std::filesystem::path& path) {
  return model::load_tensor_model<LocusMethod, LocusTensor>(path, kFormat, from_json);
}

void LocusMethod::save(const std::filesystem::path& path) const {
  model::save_tensor_model(path, kFormat, to_json(config_), tensors_);
}

std::filesystem::path LocusMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_LOCUS_MODEL"); env && *env) return env;
  return model_path("locus.dscm");
}

Features LocusMethod::segment_features(const std::vector<SegmentInput>& inputs) const {
  const LocusConfig& c = config_;
  const std::size_t cells = static_cast<std::size_t>(c.grid_x) * c.grid_y * c.grid_z;
  Features out(static_cast<Eigen::Index>(inputs.size()), c.feature_dim);
  for (std::size_t s = 0; s < inputs.size(); ++s) {
    if (inputs[s].grid.size() != cells) throw Error("locus: a segment input of the wrong grid size");
    auto h = conv_relu(inputs[s].grid, 1, c.grid_z, c.grid_y, c.grid_x, tensors_[0], tensors_[1]);
    h = max_pool(h, c.conv1, c.grid_z, c.grid_y, c.grid_x);
    h = conv_relu(h, c.conv1, c.grid_z / 2, c.grid_y / 2, c.grid_x / 2, tensors_[2], tensors_[3]);
    h = max_pool(h, c.conv2, c.grid_z / 2, c.grid_y / 2, c.grid_x / 2);
    for (float e : inputs[s].extent) h.push_back(e / 10.f);
    h = dense(dense(h, tensors_[4], tensors_[5], true), tensors_[6], tensors_[7], false);
    double n = 0;
    for (float v : h) n += static_cast<double>(v) * v;
    const float inv = n > 0 ? static_cast<float>(1 / std::sqrt(n)) : 0.f;
    for (int k = 0; k < c.feature_dim; ++k) out(static_cast<Eigen::Index>(s), k) = h[k] * inv;
  }
  return out;
}

FrameSegments LocusMethod::frame_segments(const std::vector<Segment>& segments) const {
  std::vector<SegmentInput> inputs;
  FrameSegments out;
  for (const auto& s : segments) {
    inputs.push_back(segment_input(s, config_));
    out.centroids.push_back(s.centroid);
  }
  out.features = segment_features(inputs);
  return out;
}

std::vector<float> LocusMethod::describe_segments(const std::vector<Segment>& segments) const {
  if (static_cast<int>(segments.size()) <= config_.spatial_k) return {};
  const FrameSegments s = frame_segments(segments);
  return global_descriptor(s.features, spatial_pool(s.features, s.centroids, config_.spatial_k, config_.pooling_beta),
                           config_.power_alpha);
}

namespace {

// The method's Descriptor of a global descriptor (empty: too few segments, zeros flagged in aux).
Descriptor to_descriptor(std::vector<float> values, const LocusConfig& config) {
  Descriptor d;
  d.values = std::move(values);
  const bool ok = !d.values.empty();
  if (!ok) d.values.assign(static_cast<std::size_t>(config.feature_dim) * config.feature_dim, 0.f);
  d.rows = 1;
  d.cols = static_cast<std::uint32_t>(d.values.size());
  d.key = d.values;
  d.aux = {ok ? 1.f : 0.f};
  return d;
}

}  // namespace

Descriptor LocusMethod::describe(const PointCloud& cloud) const {
  return to_descriptor(describe_segments(segment_cloud(cloud, config_.segmentation)), config_);
}

LocusTemporalMethod::LocusTemporalMethod(LocusMethod segments, TemporalConfig temporal)
    : LocusMethod(std::move(segments)), temporal_(temporal) {
  temporal_.validate();
}

std::vector<float> LocusTemporalMethod::describe_segments_with_past(
    const std::vector<Segment>& current, const std::vector<std::vector<Segment>>& past,
    const std::vector<Eigen::Isometry3f>& past_poses) const {
  const LocusConfig& c = config();
  if (static_cast<int>(current.size()) <= c.spatial_k) return {};
  if (past.size() != past_poses.size()) throw Error("locus: one pose per past frame needed");
  const FrameSegments now = frame_segments(current);
  std::vector<FrameSegments> before;
  std::vector<Features> before_features;
  for (const auto& p : past) {
    before.push_back(frame_segments(p));
    before_features.push_back(before.back().features);
  }
  const Features spatial = spatial_pool(now.features, now.centroids, c.spatial_k, c.pooling_beta);
  const Features temporal = temporal_pool(now.features, before_features,
                                          temporal_links(now, before, past_poses, temporal_), c.pooling_beta);
  return global_descriptor(now.features, (spatial + temporal) / 2, c.power_alpha);
}

Descriptor LocusTemporalMethod::describe(const PointCloud& cloud) const { return describe_with_past(cloud, {}); }

Descriptor LocusTemporalMethod::describe_with_past(const PointCloud& cloud, const std::vector<PastFrame>& past) const {
  const auto& seg = config().segmentation;
  std::vector<std::vector<Segment>> before;
  std::vector<Eigen::Isometry3f> poses;
  for (std::size_t n = 0; n < past.size() && static_cast<int>(n) < temporal_.frames; ++n) {
    if (!past[n].pose.allFinite()) throw Error("locus: a past frame's pose is not finite");
    before.push_back(segment_cloud(past[n].cloud, seg));
    poses.emplace_back(past[n].pose.cast<float>());
  }
  return to_descriptor(describe_segments_with_past(segment_cloud(cloud, seg), before, poses), config());
}

double LocusMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  const std::size_t n = static_cast<std::size_t>(config_.feature_dim) * config_.feature_dim;
  if (a.values.size() != n || b.values.size() != n || a.aux.size() != 1 || b.aux.size() != 1)
    throw Error(name() + ": descriptors of another shape (expected 1 x " + std::to_string(n) + ")");
  if (a.aux[0] == 0.f || b.aux[0] == 0.f) return -2.0;
  return -l2_distance(a.values.data(), b.values.data(), n);
}

}  // namespace dsc::locus
