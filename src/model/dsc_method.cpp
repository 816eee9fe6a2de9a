#include "dsc/dsc_method.hpp"

#include <algorithm>
#include <cmath>
#include <malloc.h>
#include <cstdlib>
#include <limits>
#include <optional>

#include <cblas.h>

#include "dsc/atomic_file.hpp"
#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/resources.hpp"
#include "fast_method.hpp"
#include "method_impl.hpp"
#ifdef DSC_HAVE_TORCH
#include "network.hpp"
#endif

namespace dsc {

void set_num_threads(int n) {
  if (n < 1) throw Error("set_num_threads: need at least 1 thread");
  openblas_set_num_threads(1);
#ifdef DSC_HAVE_TORCH
  torch::set_num_threads(n);
#endif
}

void tune_malloc_for_tensors(std::size_t bytes) {
  const int b = static_cast<int>(std::min<std::size_t>(bytes, static_cast<std::size_t>(1) << 30));
  mallopt(M_MMAP_THRESHOLD, b);
  mallopt(M_TRIM_THRESHOLD, b);
}

DscMethod::DscMethod(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {
  if (!impl_ || !impl_->fast) throw Error("DscMethod: empty implementation", Error::Kind::Internal);
  canonical_ = impl_->blob.config.canonical_heading;
  signature_weight_ = impl_->blob.config.signature_weight;
  loop_threshold_ = impl_->blob.config.loop_threshold;
}

DscMethod DscMethod::with_canonical_heading(bool on) const {
  DscMethod m(*this);
  if (on != canonical_) m.loop_threshold_ = std::numeric_limits<double>::infinity();  // another similarity
  m.canonical_ = on;
  return m;
}

DscMethod DscMethod::with_signature_weight(double w) const {
  if (!(w >= 0.0 && w <= NetworkConfig::kMaxSignatureWeight))
    throw Error("dsc: signature weight must be in [0, " + std::to_string(int(NetworkConfig::kMaxSignatureWeight)) +
                "], got " + std::to_string(w));
  DscMethod m(*this);
  if (w != signature_weight_) m.loop_threshold_ = std::numeric_limits<double>::infinity();  // another similarity
  m.signature_weight_ = w;
  return m;
}

DscMethod DscMethod::with_loop_threshold(double t) const {
  if (!(t > 0.0 && (t <= NetworkConfig::kMaxLoopThreshold || std::isinf(t))))
    throw Error("dsc: loop threshold must be in (0, " + std::to_string(int(NetworkConfig::kMaxLoopThreshold)) +
                "] or infinite (no gate), got " + std::to_string(t));
  DscMethod m(*this);
  m.loop_threshold_ = t;
  return m;
}

std::optional<double> DscMethod::loop_threshold() const {
  if (std::isinf(loop_threshold_)) return std::nullopt;
  return loop_threshold_;
}

double DscMethod::canonical_heading(const PointCloud& cloud) {
  double c = 0.0, s = 0.0;
  for (const auto& p : cloud.points) {
    const double x = p.x, y = p.y, r2 = x * x + y * y;
    if (!(r2 >= 9.0 && r2 <= 3600.0)) continue;  // also drops NaN and infinite points
    c += x * x - y * y;
    s += 2.0 * x * y;
  }
  return c == 0.0 && s == 0.0 ? 0.0 : 0.5 * std::atan2(s, c);
}

#ifdef DSC_HAVE_TORCH
DscMethod DscMethod::random_init(std::uint64_t seed, const NetworkConfig& config) {
  model::DscNet net(config);
  net->reset_parameters(seed);
  return model::make_method(*net);
}

DscMethod DscMethod::load(const std::filesystem::path& path) {
  auto net = model::load_network(path);
  return model::make_method(*net);
}
#else
// Without LibTorch: no initialiser (its random weights are torch's parameter order and
// generator), and model files go straight to the fast path (the weights the torch network
// would hold, the same floats).
DscMethod DscMethod::random_init(std::uint64_t, const NetworkConfig&) {
  throw Error("DscMethod::random_init needs the LibTorch network: this dsc was built with DSC_BUILD_TRAINING=OFF");
}

DscMethod DscMethod::load(const std::filesystem::path& path) {
  return model::method_from_blob(model::decode_model(read_file(path), path.string()), path.string());
}
#endif

void DscMethod::save(const std::filesystem::path& path) const {
  model::ModelBlob blob = impl_->blob;  // how this method uses the network goes into the file too
  blob.config.canonical_heading = canonical_;
  blob.config.signature_weight = static_cast<float>(signature_weight_);
  blob.config.loop_threshold = static_cast<float>(loop_threshold_);
  write_file_atomic(path, model::encode_model(blob));
}

std::filesystem::path DscMethod::default_model_path() { return model_path("dsc-default.dscm"); }

const NetworkConfig& DscMethod::config() const { return impl_->blob.config; }

DscMethod DscMethod::with_yaw_hypotheses(int n) const {
  if (n < 1 || n > 360) throw Error("yaw hypotheses: need 1 to 360, got " + std::to_string(n));
  DscMethod m(impl_);
  m.yaw_hypotheses_ = n;
  if (n != 1) m.loop_threshold_ = std::numeric_limits<double>::infinity();  // another similarity
  return m;
}

std::string DscMethod::name() const {
  std::string n = yaw_hypotheses_ == 1 ? std::string("dsc") : "dsc-yaw" + std::to_string(yaw_hypotheses_);
  if (signature_weight_ != double(config().signature_weight))
    n += signature_weight_ > 0.0 ? "-sig" + std::to_string(static_cast<long>(std::lround(100.0 * signature_weight_)))
                                 : std::string("-nosig");
  if (canonical_ != config().canonical_heading) n += canonical_ ? "-canon" : "-nocanon";
  return n;
}

Descriptor DscMethod::describe_features(const SegmentFeatures& features) const {
  const auto dim = static_cast<std::size_t>(config().output_dim);
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(yaw_hypotheses_);
  d.cols = static_cast<std::uint32_t>(dim);
  d.values.reserve(dim * static_cast<std::size_t>(yaw_hypotheses_));
  // A turn about z changes neither kNN graph (distances in the x-y plane and the eigenvalues are
  // unchanged), so the graph is built once and only the Euclidean node features are turned.
  model::GraphInput g = model::build_graph(features, config());
  const std::vector<float> upright = g.euclidean;
  for (int r = 0; r < yaw_hypotheses_; ++r) {
    if (r > 0) {
      // Counter-clockwise by 2 pi r / n.
      const double a = 2.0 * 3.14159265358979323846 * r / yaw_hypotheses_;
      const double c = std::cos(a), s = std::sin(a);
      for (std::size_t i = 0; i + 2 < upright.size(); i += 3) {
        g.euclidean[i] = static_cast<float>(c * upright[i] - s * upright[i + 1]);
        g.euclidean[i + 1] = static_cast<float>(s * upright[i] + c * upright[i + 1]);
      }
    }
    const std::vector<float> row = impl_->fast->forward(g);
    d.values.insert(d.values.end(), row.begin(), row.end());
  }
  d.key.assign(d.values.begin(), d.values.begin() + static_cast<std::ptrdiff_t>(dim));
  d.aux = yaw_signature(features);
  return d;
}

std::vector<float> DscMethod::yaw_signature(const SegmentFeatures& f) {
  const std::size_t n = static_cast<std::size_t>(f.num_segments());
  if (f.max_z.size() != n || f.counts.size() != n) throw Error("dsc: segment features have no max_z / counts");
  std::vector<float> sig(n, 0.f);  // sector-major, as the segments
  for (std::size_t i = 0; i < n; ++i)
    if (f.counts[i] > 0) sig[i] = std::max(0.f, f.max_z[i] + kYawSignatureOffset);
  return sig;
}

std::vector<double> DscMethod::signature_scores(const Descriptor& a, const Descriptor& b) const {
  const auto& seg = config().features.segmentation;
  const int S = seg.num_sectors, R = seg.num_rings;
  const std::size_t n = static_cast<std::size_t>(S) * static_cast<std::size_t>(R);
  // A canonical heading after the signature: the signatures are of the turned scans.
  if (a.aux.size() != b.aux.size() || (a.aux.size() != n && a.aux.size() != n + 1)) return {};
  // Column (sector) norms; an empty sector is skipped, as Scan Context does.
  std::vector<double> na(static_cast<std::size_t>(S), 0.0), nb(static_cast<std::size_t>(S), 0.0);
  for (int c = 0; c < S; ++c)
    for (int r = 0; r < R; ++r) {
      na[static_cast<std::size_t>(c)] += double(a.aux[static_cast<std::size_t>(c * R + r)]) * a.aux[static_cast<std::size_t>(c * R + r)];
      nb[static_cast<std::size_t>(c)] += double(b.aux[static_cast<std::size_t>(c * R + r)]) * b.aux[static_cast<std::size_t>(c * R + r)];
    }
  // score(k) = mean over sectors j of cos(a's sector j, b's sector j - k): b's sensor turned by
  // +k sectors sees a's sector j at its own j - k. -2 where no sector is non-empty in both.
  // The dot products of a shift are summed ring by ring for all sectors at once (a's rings
  // transposed, b's transposed and laid out twice so that sector (j - k) mod S is j + S - k):
  // each sum in the same order as a sector-by-sector loop, so the same bits, vectorised.
  const std::size_t s = static_cast<std::size_t>(S), s2 = 2 * s;
  std::vector<double> at(static_cast<std::size_t>(R) * s), bt(static_cast<std::size_t>(R) * s2), dot(s);
  for (std::size_t c = 0; c < s; ++c)
    for (std::size_t r = 0; r < static_cast<std::size_t>(R); ++r) {
      at[r * s + c] = a.aux[c * static_cast<std::size_t>(R) + r];
      bt[r * s2 + c] = bt[r * s2 + c + s] = b.aux[c * static_cast<std::size_t>(R) + r];
    }
  std::vector<double> score(s, -2.0);
  for (std::size_t k = 0; k < s; ++k) {
    std::fill(dot.begin(), dot.end(), 0.0);
    for (std::size_t r = 0; r < static_cast<std::size_t>(R); ++r) {
      const double* ar = at.data() + r * s;
      const double* br = bt.data() + r * s2 + (s - k);
      for (std::size_t j = 0; j < s; ++j) dot[j] += ar[j] * br[j];
    }
    double sum = 0.0;
    int count = 0;
    for (std::size_t j = 0; j < s; ++j) {
      const std::size_t jb = j >= k ? j - k : j + s - k;  // (j - k) mod S
      const double nn = na[j] * nb[jb];
      if (nn == 0.0) continue;
      sum += dot[j] / std::sqrt(nn);
      ++count;
    }
    if (count) score[k] = sum / count;
  }
  return score;
}

std::optional<double> DscMethod::signature_distance(const Descriptor& a, const Descriptor& b) const {
  const std::vector<double> score = signature_scores(a, b);
  if (score.empty()) return std::nullopt;
  const double best = *std::max_element(score.begin(), score.end());
  if (best <= -2.0) return std::nullopt;
  return 1.0 - best;
}

std::optional<double> DscMethod::relative_yaw(const Descriptor& a, const Descriptor& b) const {
  const std::vector<double> score = signature_scores(a, b);
  if (score.empty()) return std::nullopt;
  const int S = static_cast<int>(score.size());
  const std::size_t n = static_cast<std::size_t>(S) * static_cast<std::size_t>(config().features.segmentation.num_rings);
  const double turn = a.aux.size() == n + 1 ? double(a.aux[n]) - double(b.aux[n]) : 0.0;
  const int best = static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
  if (score[static_cast<std::size_t>(best)] <= -2.0) return std::nullopt;  // no sector seen in both
  // Sub-sector refinement: the vertex of the parabola through the best score and its neighbours.
  const double l = score[static_cast<std::size_t>((best + S - 1) % S)], m = score[static_cast<std::size_t>(best)],
               r = score[static_cast<std::size_t>((best + 1) % S)];
  double offset = 0.0;
  const double curvature = l - 2 * m + r;
  if (l > -2.0 && r > -2.0 && curvature < 0.0) offset = std::clamp(0.5 * (l - r) / curvature, -0.5, 0.5);
  constexpr double kPi = 3.14159265358979323846;
  double yaw = (best + offset) * 2.0 * kPi / S + turn;
  yaw -= 2.0 * kPi * std::round(yaw / (2.0 * kPi));
  if (yaw <= -kPi) yaw += 2.0 * kPi;
  return yaw;
}

std::vector<std::vector<float>> DscMethod::query_keys(const Descriptor& d) const {
  if (d.rows <= 1 || d.cols == 0 || static_cast<std::size_t>(d.rows) * d.cols != d.values.size()) return {d.key};
  std::vector<std::vector<float>> keys(d.rows);
  for (std::uint32_t r = 0; r < d.rows; ++r)
    keys[r].assign(d.values.begin() + static_cast<std::ptrdiff_t>(r * d.cols),
                   d.values.begin() + static_cast<std::ptrdiff_t>((r + 1) * d.cols));
  return keys;
}

Descriptor DscMethod::describe(const PointCloud& cloud) const { return describe_points(cloud.points.data(), cloud.size()); }

Descriptor DscMethod::describe_points(const Point* points, std::size_t count) const {
  if (!canonical_) return describe_features(compute_segment_features(points, count, config().features));
  PointCloud turned;
  if (count > 0) turned.points.assign(points, points + count);
  const double heading = canonical_heading(turned);
  const float c = static_cast<float>(std::cos(heading)), s = static_cast<float>(std::sin(heading));
  for (auto& p : turned.points) {  // by -heading
    const float x = p.x, y = p.y;
    p.x = c * x + s * y;
    p.y = c * y - s * x;
  }
  Descriptor d = describe_features(compute_segment_features(turned, config().features));
  d.aux.push_back(static_cast<float>(heading));
  return d;
}

double DscMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  if (a.values.size() != b.values.size() || a.rows != b.rows)
    throw Error("dsc similarity: descriptors of different sizes (" + std::to_string(a.rows) + " x " +
                std::to_string(a.values.size()) + " and " + std::to_string(b.rows) + " x " +
                std::to_string(b.values.size()) + " values)");
  double d = 0.0;
  if (signature_weight_ > 0.0) {
    // Frames without a signature of this grid (or with no common sector) count as the farthest.
    d = signature_weight_ * signature_distance(a, b).value_or(2.0);
  }
  if (a.rows <= 1) return -(l2_distance(a.values.data(), b.values.data(), a.values.size()) + d);
  if (a.cols != b.cols || static_cast<std::size_t>(a.rows) * a.cols != a.values.size())
    throw Error("dsc similarity: " + std::to_string(a.values.size()) + " values are not " + std::to_string(a.rows) +
                " yaw hypotheses of " + std::to_string(a.cols));
  const std::size_t dim = a.cols;
  double best = l2_distance(a.values.data(), b.values.data(), dim);
  for (std::uint32_t r = 1; r < a.rows; ++r)
    best = std::min({best, l2_distance(a.values.data() + r * dim, b.values.data(), dim),
                     l2_distance(a.values.data(), b.values.data() + r * dim, dim)});
  return -(best + d);
}

}  // namespace dsc
