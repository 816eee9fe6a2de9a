// OverlapNet: the range image of a scan, the leg's convolutions and the two heads' plain forward
// (OpenBLAS sgemm; no LibTorch needed for inference). Written from the paper and the behaviour of
// its public code (PRBonn/OverlapNet): the projection, the normals, the delta and correlation
// heads; docs/baselines.md says where and why this differs.
#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include "dsc/error.hpp"
#include "dsc/overlapnet.hpp"
#include "dsc/resources.hpp"
#include "dsc/splitmix64.hpp"
#include "tensor_file.hpp"

namespace dsc::overlapnet {

namespace {

constexpr model::TensorFileFormat kFormat{{'D', 'S', 'C', 'O', 'V', 'L', 'P', '1'}, OverlapNetConfig::kFormatVersion,
                                          "OverlapNet model file"};

nlohmann::json to_json(const OverlapNetConfig& c) {
  nlohmann::json leg = nlohmann::json::array();
  for (const auto& l : c.leg) leg.push_back({l.out, l.kh, l.kw, l.sh, l.sw});
  return {{"rows", c.range.rows}, {"cols", c.range.cols}, {"fov_up_deg", c.range.fov_up_deg},
          {"fov_down_deg", c.range.fov_down_deg}, {"max_range", c.range.max_range},
          {"intensity", c.range.intensity}, {"leg", leg}, {"block", c.block},
          {"head1", c.head1}, {"head2", c.head2}, {"head3", c.head3}};
}

OverlapNetConfig from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("overlapnet config: not a JSON object");
  const auto num = [&](const std::string& key) {
    const auto& v = j.at(key);
    if (!v.is_number()) throw Error("overlapnet config: " + key + " is not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::abs(d) > 1e6) throw Error("overlapnet config: " + key + " out of range");
    return d;
  };
  const auto integer = [](const nlohmann::json& v, const std::string& key) {
    if (!v.is_number_integer() || std::llabs(v.get<std::int64_t>()) > 100000)
      throw Error("overlapnet config: " + key + " is not an integer in range");
    return v.get<int>();
  };
  OverlapNetConfig c;
  c.range.rows = integer(j.at("rows"), "rows");
  c.range.cols = integer(j.at("cols"), "cols");
  c.range.fov_up_deg = num("fov_up_deg");
  c.range.fov_down_deg = num("fov_down_deg");
  c.range.max_range = num("max_range");
  if (!j.at("intensity").is_boolean()) throw Error("overlapnet config: intensity is not a boolean");
  c.range.intensity = j.at("intensity").get<bool>();
  const auto& leg = j.at("leg");
  if (!leg.is_array() || leg.empty() || leg.size() > 32) throw Error("overlapnet config: leg needs 1 to 32 layers");
  c.leg.clear();
  for (const auto& l : leg) {
    if (!l.is_array() || l.size() != 5) throw Error("overlapnet config: a leg layer is [out, kh, kw, sh, sw]");
    c.leg.push_back({integer(l[0], "leg"), integer(l[1], "leg"), integer(l[2], "leg"), integer(l[3], "leg"),
                     integer(l[4], "leg")});
  }
  c.block = integer(j.at("block"), "block");
  c.head1 = integer(j.at("head1"), "head1");
  c.head2 = integer(j.at("head2"), "head2");
  c.head3 = integer(j.at("head3"), "head3");
  c.validate();
  return c;
}

float sigmoid(float v) { return 1.f / (1.f + std::exp(-v)); }

}  // namespace

void RangeConfig::validate() const {
  if (rows < 1 || rows > 1024 || cols < 8 || cols > 8192) throw Error("overlapnet range: rows in [1, 1024], cols in [8, 8192]");
  if (!(fov_up_deg > fov_down_deg) || fov_up_deg > 90 || fov_down_deg < -90)
    throw Error("overlapnet range: fov_down_deg < fov_up_deg, both within [-90, 90]");
  if (!(max_range > 0) || max_range > 1000) throw Error("overlapnet range: max_range in (0, 1000]");
}

std::size_t RangeImage::valid_count() const {
  return static_cast<std::size_t>(std::count_if(range.begin(), range.end(), [](float r) { return r > 0.f; }));
}

namespace {

template <class PointAt>
RangeImage project(std::size_t n, PointAt point_at, const RangeConfig& c) {
  c.validate();
  RangeImage img;
  img.rows = c.rows;
  img.cols = c.cols;
  const std::size_t pixels = static_cast<std::size_t>(c.rows) * c.cols;
  img.range.assign(pixels, -1.f);
  img.vertex.assign(pixels * 3, 0.f);
  img.intensity.assign(pixels, 0.f);
  const double up = c.fov_up_deg * M_PI / 180, down = c.fov_down_deg * M_PI / 180, fov = up - down;
  for (std::size_t i = 0; i < n; ++i) {
    const auto [x, y, z, intensity] = point_at(i);
    const double depth = std::sqrt(static_cast<double>(x) * x + static_cast<double>(y) * y + static_cast<double>(z) * z);
    if (!(depth > 0) || depth > c.max_range || !std::isfinite(depth)) continue;
    const double yaw = -std::atan2(static_cast<double>(y), static_cast<double>(x));
    const double pitch = std::asin(static_cast<double>(z) / depth);
    const double u = 0.5 * (yaw / M_PI + 1.0) * c.cols;
    const double v = (1.0 - (pitch - down) / fov) * c.rows;
    const int col = std::clamp(static_cast<int>(std::floor(u)), 0, c.cols - 1);
    const int row = std::clamp(static_cast<int>(std::floor(v)), 0, c.rows - 1);
    const std::size_t p = static_cast<std::size_t>(row) * c.cols + col;
    // The nearest point wins; ties: the first.
    if (img.range[p] > 0.f && !(static_cast<float>(depth) < img.range[p])) continue;
    img.range[p] = static_cast<float>(depth);
    img.vertex[3 * p] = x;
    img.vertex[3 * p + 1] = y;
    img.vertex[3 * p + 2] = z;
    img.intensity[p] = std::isfinite(intensity) ? intensity : 0.f;  // a NaN or inf intensity reads as none
  }
  return img;
}

}  // namespace

RangeImage range_image(const PointCloud& cloud, const RangeConfig& config) {
  return project(cloud.size(), [&](std::size_t i) {
    const Point& p = cloud.points[i];
    return std::array<float, 4>{p.x, p.y, p.z, p.intensity};
  }, config);
}

RangeImage range_image(const std::vector<Eigen::Vector3f>& points, const RangeConfig& config) {
  return project(points.size(), [&](std::size_t i) {
    return std::array<float, 4>{points[i].x(), points[i].y(), points[i].z(), 0.f};
  }, config);
}

int input_channels(const RangeConfig& config) { return config.intensity ? 5 : 4; }

std::vector<float> network_input(const RangeImage& img, const RangeConfig& config) {
  if (img.rows != config.rows || img.cols != config.cols)
    throw Error("overlapnet: a range image of " + std::to_string(img.rows) + " x " + std::to_string(img.cols) +
                ", the network reads " + std::to_string(config.rows) + " x " + std::to_string(config.cols));
  const std::size_t P = static_cast<std::size_t>(img.rows) * img.cols;
  std::vector<float> in(static_cast<std::size_t>(input_channels(config)) * P, 0.f);
  const auto vert = [&](int r, int c) { return Eigen::Map<const Eigen::Vector3f>(img.vertex.data() + 3 * (static_cast<std::size_t>(r) * img.cols + c)); };
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const std::size_t p = static_cast<std::size_t>(r) * img.cols + c;
      if (!img.valid(r, c)) {
        in[p] = -1.f;
        continue;
      }
      in[p] = static_cast<float>(img.range[p] / config.max_range);
      if (config.intensity) in[4 * P + p] = img.intensity[p];
      const int right = (c + 1) % img.cols;
      if (r + 1 >= img.rows || !img.valid(r, right) || !img.valid(r + 1, c)) continue;
      const Eigen::Vector3f o = vert(r, c);
      const Eigen::Vector3f du = vert(r, right) - o, dv = vert(r + 1, c) - o;
      if (!(du.norm() > 0) || !(dv.norm() > 0)) continue;
      const Eigen::Vector3f w = dv.normalized().cross(du.normalized());
      const float norm = w.norm();
      if (!(norm > 0)) continue;
      for (int k = 0; k < 3; ++k) in[(1 + k) * P + p] = w[k] / norm;
    }
  return in;
}

double ground_truth_overlap(const RangeImage& a, const RangeImage& b, const Eigen::Isometry3d& b_from_a,
                            const RangeConfig& config, double tolerance) {
  if (a.rows != config.rows || a.cols != config.cols || b.rows != config.rows || b.cols != config.cols)
    throw Error("overlapnet: ground_truth_overlap needs two range images of the configuration's size");
  std::vector<Eigen::Vector3f> moved;
  for (std::size_t p = 0; p < a.range.size(); ++p)
    if (a.range[p] > 0.f)
      moved.push_back((b_from_a * Eigen::Map<const Eigen::Vector3f>(a.vertex.data() + 3 * p).cast<double>()).cast<float>());
  if (moved.empty()) return 0.0;
  const RangeImage seen = range_image(moved, config);
  std::size_t hits = 0;
  for (std::size_t p = 0; p < seen.range.size(); ++p)
    if (seen.range[p] > 0.f && b.range[p] > 0.f && std::abs(seen.range[p] - b.range[p]) < tolerance) ++hits;
  return static_cast<double>(hits) / static_cast<double>(moved.size());
}

void OverlapNetConfig::validate() const {
  range.validate();
  if (leg.empty() || leg.size() > 32) throw Error("overlapnet config: the leg needs 1 to 32 layers");
  int h = range.rows, w = range.cols;
  for (const auto& l : leg) {
    if (l.out < 1 || l.out > 1024 || l.kh < 1 || l.kh > h || l.kw < 1 || l.kw % 2 == 0 || l.kw > 63 || l.sh < 1 ||
        l.sw < 1 || w % l.sw != 0)
      throw Error("overlapnet config: a leg layer needs out in [1, 1024], 1 <= kh <= its input rows, odd kw <= 63, "
                  "strides >= 1, and a column stride dividing its input columns");
    h = (h - l.kh) / l.sh + 1;
    w /= l.sw;
  }
  if (h != 1) throw Error("overlapnet config: the leg must end in one row (it ends in " + std::to_string(h) + ")");
  if (block < 1 || w % block != 0 || w / block < 3)
    throw Error("overlapnet config: block must divide the leg's " + std::to_string(w) + " columns into at least 3");
  if (head1 < 1 || head1 > 1024 || head2 < 1 || head2 > 1024 || head3 < 1 || head3 > 1024)
    throw Error("overlapnet config: head1, head2, head3 in [1, 1024]");
}

int OverlapNetConfig::feature_columns() const {
  int w = range.cols;
  for (const auto& l : leg) w /= l.sw;
  return w;
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> overlapnet_tensor_shapes(const OverlapNetConfig& c) {
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> s;
  int in = input_channels(c.range);
  for (std::size_t i = 0; i < c.leg.size(); ++i) {
    const auto& l = c.leg[i];
    const std::string n = "leg" + std::to_string(i + 1);
    s.push_back({n + ".weight", {l.out, in, l.kh, l.kw}});
    s.push_back({n + ".bias", {l.out}});
    in = l.out;
  }
  const int nb = c.blocks() - 2;
  s.push_back({"head1.weight", {c.head1, c.feature_channels(), 1, c.block}});
  s.push_back({"head1.bias", {c.head1}});
  s.push_back({"head2.weight", {c.head2, c.head1, c.block, 1}});
  s.push_back({"head2.bias", {c.head2}});
  s.push_back({"head3.weight", {c.head3, c.head2, 3, 3}});
  s.push_back({"head3.bias", {c.head3}});
  s.push_back({"fc.weight", {1, static_cast<std::int64_t>(c.head3) * nb * nb}});
  s.push_back({"fc.bias", {1}});
  return s;
}

std::vector<float> circular_conv(const std::vector<float>& in, int cin, int H, int W, const std::vector<float>& w,
                                 const std::vector<float>& b, const LegLayer& l, bool relu, int* out_h, int* out_w) {
  const int Ho = (H - l.kh) / l.sh + 1, Wo = W / l.sw, pad = l.kw / 2;
  const int K = cin * l.kh * l.kw;
  if (in.size() != static_cast<std::size_t>(cin) * H * W || w.size() != static_cast<std::size_t>(l.out) * K ||
      b.size() != static_cast<std::size_t>(l.out) || Ho < 1 || W % l.sw != 0)
    throw Error("overlapnet: circular_conv of mismatched sizes", Error::Kind::Internal);
  // im2col of every output pixel (K x Ho Wo), one sgemm.
  const std::size_t N = static_cast<std::size_t>(Ho) * Wo;
  std::vector<float> cols(static_cast<std::size_t>(K) * N);
  std::size_t k = 0;
  for (int c = 0; c < cin; ++c)
    for (int dy = 0; dy < l.kh; ++dy)
      for (int dx = 0; dx < l.kw; ++dx, ++k)
        for (int y = 0; y < Ho; ++y) {
          const float* src = in.data() + (static_cast<std::size_t>(c) * H + y * l.sh + dy) * W;
          float* dst = cols.data() + k * N + static_cast<std::size_t>(y) * Wo;
          for (int x = 0; x < Wo; ++x) {
            int col = x * l.sw + dx - pad;
            col = col < 0 ? col + W : (col >= W ? col - W : col);
            dst[x] = src[col];
          }
        }
  std::vector<float> out(static_cast<std::size_t>(l.out) * N);
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, l.out, static_cast<int>(N), K, 1.f, w.data(), K, cols.data(),
              static_cast<int>(N), 0.f, out.data(), static_cast<int>(N));
  for (int o = 0; o < l.out; ++o) {
    float* row = out.data() + static_cast<std::size_t>(o) * N;
    const float bias = b[static_cast<std::size_t>(o)];
    for (std::size_t q = 0; q < N; ++q) row[q] = relu ? std::max(row[q] + bias, 0.f) : row[q] + bias;
  }
  *out_h = Ho;
  *out_w = Wo;
  return out;
}

std::vector<float> correlation(const Features& a, const Features& b) {
  if (a.channels != b.channels || a.columns != b.columns || a.columns < 1)
    throw Error("overlapnet: correlation of feature volumes of different shapes");
  const int W = a.columns;
  std::vector<float> corr(static_cast<std::size_t>(W), 0.f);
  for (int s = 0; s < W; ++s) {
    double sum = 0;
    for (int c = 0; c < a.channels; ++c)
      for (int i = 0; i < W; ++i) sum += static_cast<double>(a.at(c, i)) * b.at(c, (i + s) % W);
    corr[static_cast<std::size_t>(s)] = static_cast<float>(sum / W);
  }
  return corr;
}

OverlapNetMethod::OverlapNetMethod(OverlapNetConfig config, std::vector<OverlapNetTensor> tensors)
    : config_(std::move(config)), tensors_(std::move(tensors)) {
  config_.validate();
  openblas_set_num_threads(1);  // callers describe and score several pairs at once (FastNet's reason)
  const auto shapes = overlapnet_tensor_shapes(config_);
  if (tensors_.size() != shapes.size())
    throw Error("overlapnet: " + std::to_string(tensors_.size()) + " tensors, the configuration needs " +
                std::to_string(shapes.size()));
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    std::int64_t n = 1;
    for (auto d : shapes[i].second) n *= d;
    if (tensors_[i].shape != shapes[i].second || tensors_[i].data.size() != static_cast<std::size_t>(n))
      throw Error("overlapnet: tensor " + std::to_string(i) + " (" + shapes[i].first + ") has the wrong shape");
    for (float v : tensors_[i].data)
      if (!std::isfinite(v)) throw Error("overlapnet: tensor " + shapes[i].first + " holds a non-finite value");
  }
}

OverlapNetMethod OverlapNetMethod::random_init(std::uint64_t seed, const OverlapNetConfig& config) {
  config.validate();
  SplitMix64 rng(seed);
  std::vector<OverlapNetTensor> t;
  for (const auto& [name, shape] : overlapnet_tensor_shapes(config)) {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    OverlapNetTensor x{name, shape, std::vector<float>(static_cast<std::size_t>(n), 0.f)};
    if (shape.size() > 1) {  // Kaiming-uniform over the fan-in
      const double bound = std::sqrt(6.0 / static_cast<double>(n / shape[0]));
      for (auto& v : x.data) v = static_cast<float>((2 * rng.uniform() - 1) * bound);
    }
    t.push_back(std::move(x));
  }
  return OverlapNetMethod(config, std::move(t));
}

OverlapNetMethod OverlapNetMethod::load(const std::filesystem::path& path) {
  return model::load_tensor_model<OverlapNetMethod, OverlapNetTensor>(path, kFormat, from_json);
}

void OverlapNetMethod::save(const std::filesystem::path& path) const {
  model::save_tensor_model(path, kFormat, to_json(config_), tensors_);
}

std::filesystem::path OverlapNetMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_OVERLAPNET_MODEL"); env && *env) return env;
  return model_path("overlapnet.dscm");
}

Features OverlapNetMethod::leg(const std::vector<float>& input) const {
  int C = input_channels(config_.range), H = config_.range.rows, W = config_.range.cols;
  if (input.size() != static_cast<std::size_t>(C) * H * W)
    throw Error("overlapnet: a network input of the wrong size");
  std::vector<float> x = input;
  for (std::size_t i = 0; i < config_.leg.size(); ++i) {
    int h = 0, w = 0;
    x = circular_conv(x, C, H, W, tensors_[2 * i].data, tensors_[2 * i + 1].data, config_.leg[i], true, &h, &w);
    C = config_.leg[i].out, H = h, W = w;
  }
  return Features{C, W, std::move(x)};
}

double OverlapNetMethod::overlap_head(const Features& a, const Features& b) const {
  const OverlapNetConfig& c = config_;
  const int C = c.feature_channels(), W = c.feature_columns(), B = c.block, nb = c.blocks();
  if (a.channels != C || b.channels != C || a.columns != W || b.columns != W)
    throw Error("overlapnet: feature volumes of another shape than the network's");
  const std::size_t L = 2 * c.leg.size();
  // head1: for row i (a's column) and block k of b's columns, the linear 1 x B convolution of the
  // absolute differences: one sgemm over all (i, k) with the differences laid out (C, t) per row.
  const int K1 = C * B;
  std::vector<float> delta(static_cast<std::size_t>(W) * nb * K1);
  for (int i = 0; i < W; ++i)
    for (int k = 0; k < nb; ++k) {
      float* d = delta.data() + (static_cast<std::size_t>(i) * nb + k) * K1;
      for (int ch = 0; ch < C; ++ch)
        for (int t = 0; t < B; ++t) d[ch * B + t] = std::abs(a.at(ch, i) - b.at(ch, k * B + t));
    }
  std::vector<float> h1(static_cast<std::size_t>(W) * nb * c.head1);  // [(i, k)][o]
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, W * nb, c.head1, K1, 1.f, delta.data(), K1,
              tensors_[L].data.data(), K1, 0.f, h1.data(), c.head1);
  const auto& b1 = tensors_[L + 1].data;
  // head2: B x 1 convolution, stride B, over rows i, ReLU: one sgemm over the (I, k) cells with
  // each cell's inputs laid out (o1, t), as the weights [o2][o1][t].
  const int K2 = c.head1 * B, cells = nb * nb;
  std::vector<float> in2(static_cast<std::size_t>(cells) * K2);
  for (int I = 0; I < nb; ++I)
    for (int k = 0; k < nb; ++k) {
      float* d = in2.data() + (static_cast<std::size_t>(I) * nb + k) * K2;
      for (int t = 0; t < B; ++t) {
        const float* src = h1.data() + (static_cast<std::size_t>(I * B + t) * nb + k) * c.head1;
        for (int o1 = 0; o1 < c.head1; ++o1) d[o1 * B + t] = src[o1] + b1[static_cast<std::size_t>(o1)];
      }
    }
  std::vector<float> h2(static_cast<std::size_t>(cells) * c.head2);  // [(I, k)][o2]
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, cells, c.head2, K2, 1.f, in2.data(), K2,
              tensors_[L + 2].data.data(), K2, 0.f, h2.data(), c.head2);
  const auto& b2 = tensors_[L + 3].data;
  for (int q = 0; q < cells; ++q)
    for (int o2 = 0; o2 < c.head2; ++o2) {
      float& v = h2[static_cast<std::size_t>(q) * c.head2 + o2];
      v = std::max(v + b2[static_cast<std::size_t>(o2)], 0.f);
    }
  // head3: 3 x 3, unpadded, ReLU (im2col laid out (o2, dy, dx), as the weights); fc; sigmoid.
  const int n3 = nb - 2, K3 = c.head2 * 9;
  std::vector<float> in3(static_cast<std::size_t>(n3) * n3 * K3);
  for (int y = 0; y < n3; ++y)
    for (int x = 0; x < n3; ++x) {
      float* d = in3.data() + (static_cast<std::size_t>(y) * n3 + x) * K3;
      for (int o2 = 0; o2 < c.head2; ++o2)
        for (int dy = 0; dy < 3; ++dy)
          for (int dx = 0; dx < 3; ++dx)
            d[(o2 * 3 + dy) * 3 + dx] = h2[(static_cast<std::size_t>(y + dy) * nb + x + dx) * c.head2 + o2];
    }
  std::vector<float> h3(static_cast<std::size_t>(n3) * n3 * c.head3);  // [(y, x)][o3]
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n3 * n3, c.head3, K3, 1.f, in3.data(), K3,
              tensors_[L + 4].data.data(), K3, 0.f, h3.data(), c.head3);
  const auto& b3 = tensors_[L + 5].data;
  const auto& wf = tensors_[L + 6].data;  // flattened (o3, y, x)
  double z = tensors_[L + 7].data[0];
  for (int o3 = 0; o3 < c.head3; ++o3)
    for (int q = 0; q < n3 * n3; ++q)
      z += static_cast<double>(wf[static_cast<std::size_t>(o3) * n3 * n3 + q]) *
           std::max(h3[static_cast<std::size_t>(q) * c.head3 + o3] + b3[static_cast<std::size_t>(o3)], 0.f);
  return sigmoid(static_cast<float>(z));
}

Descriptor OverlapNetMethod::describe(const PointCloud& cloud) const {
  const RangeImage img = range_image(cloud, config_.range);
  Features f = leg(network_input(img, config_.range));
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(f.channels);
  d.cols = static_cast<std::uint32_t>(f.columns);
  d.key.assign(static_cast<std::size_t>(f.channels), 0.f);
  for (int ch = 0; ch < f.channels; ++ch) {
    double s = 0;
    for (int i = 0; i < f.columns; ++i) s += f.at(ch, i);
    d.key[static_cast<std::size_t>(ch)] = static_cast<float>(s / f.columns);
  }
  d.values = std::move(f.values);
  d.aux = {static_cast<float>(static_cast<double>(img.valid_count()) / static_cast<double>(img.range.size()))};
  return d;
}

Features OverlapNetMethod::features_of(const Descriptor& d) const {
  const int C = config_.feature_channels(), W = config_.feature_columns();
  if (d.rows != static_cast<std::uint32_t>(C) || d.cols != static_cast<std::uint32_t>(W) ||
      d.values.size() != static_cast<std::size_t>(C) * W)
    throw Error("overlapnet: a descriptor of another shape (" + std::to_string(d.rows) + " x " + std::to_string(d.cols) +
                "; expected " + std::to_string(C) + " x " + std::to_string(W) + ")");
  return Features{C, W, d.values};
}

double OverlapNetMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  return overlap_head(features_of(a), features_of(b));
}

std::optional<double> OverlapNetMethod::relative_yaw(const Descriptor& a, const Descriptor& b) const {
  const auto corr = correlation(features_of(a), features_of(b));
  const int W = static_cast<int>(corr.size());
  const int s = static_cast<int>(std::max_element(corr.begin(), corr.end()) - corr.begin());
  const int shift = s > W / 2 ? s - W : s;
  return 2 * M_PI * shift / W;
}

}  // namespace dsc::overlapnet
