#include "fast_net.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <cblas.h>

#include "dsc/error.hpp"

namespace dsc::model {

namespace {

// LeakyReLU with the configured slope (monotone for slope in [0, 1)).
inline float leaky(float z, float slope) { return z > 0.f ? z : slope * z; }

// Per-thread scratch, so forward() allocates nothing after the first call on a thread.
struct Scratch {
  std::vector<float> a, b, y, nodes, vlad, input;
  std::vector<float> pool, re, im;  // layout pooling grid and its DFT (LayoutReadout::Fourier)
  std::vector<char> seen;  // layout pooling: whether a cell has a node yet
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// Stage names of a branch's EdgeConv layers (the 4th and later share the last).
constexpr std::size_t kStageNames = 4;

}  // namespace

FastNet::FastNet(const NetworkConfig& config, const NamedWeights& w) : config_(config) {
  config_.validate();
  // describe() runs on the calling thread and callers describe several scans at once (dsc eval,
  // dsc loop, dsc describe --threads): an OpenBLAS thread pool of its own would only fight them.
  // Measured inside `dsc eval --sim 07 --stride 2 --threads 2`: 7.05 ms a scan with OpenBLAS's
  // default 2 threads, 2.29 ms with 1 (one-thread benchmark: 2.45 ms). The same process-wide
  // setting dsc::set_num_threads() makes.
  openblas_set_num_threads(1);
  auto layers = [&](const std::vector<int>& widths, const std::string& prefix, int in) {
    std::vector<Layer> out;
    for (std::size_t l = 0; l < widths.size(); ++l) {
      Layer L;
      L.in = in;
      L.out = widths[l];
      const std::string name = prefix + std::to_string(l) + ".linear.";
      const auto& W = named_weight(w, name + "weight", static_cast<std::size_t>(L.out) * 2 * static_cast<std::size_t>(in));
      L.bias = named_weight(w, name + "bias", static_cast<std::size_t>(L.out));
      // W is [out, 2 in] = [W1 | W2]; uw[c_in, c] = U[c, c_in] = W1 + W2, uw[c_in, out + c] = W1[c, c_in].
      L.uw.assign(static_cast<std::size_t>(in) * 2 * static_cast<std::size_t>(L.out), 0.f);
      for (int c = 0; c < L.out; ++c)
        for (int i = 0; i < in; ++i) {
          const float w1 = W[static_cast<std::size_t>(c * 2 * in + i)];
          const float w2 = W[static_cast<std::size_t>(c * 2 * in + in + i)];
          L.uw[static_cast<std::size_t>(i * 2 * L.out + c)] = w1 + w2;
          L.uw[static_cast<std::size_t>(i * 2 * L.out + L.out + c)] = w1;
        }
      out.push_back(std::move(L));
      in = widths[l];
    }
    return out;
  };
  euclidean_ = layers(config_.euclidean_widths, "euclidean", config_.euclidean_input_dim());
  euclidean_.front().polar = config_.euclidean_frame == EdgeFrame::Polar;
  eigen_ = layers(config_.eigen_widths, "eigen", 3);
  netvlad_ = FastNetVlad(config_.node_feature_dim(), config_.netvlad_clusters, w, "netvlad.");
  const std::size_t D = static_cast<std::size_t>(config_.node_feature_dim());
  if (config_.has_layout()) {
    const std::size_t C = static_cast<std::size_t>(config_.layout_width);
    layout_wt_ = transposed(named_weight(w, "layout.weight", C * D), C, D);  // [C, D] -> [D, C]
    layout_b_ = named_weight(w, "layout.bias", C);
    if (config_.fourier_readout()) {
      const int S = config_.layout_sectors;
      for (int t = 0; t < S; ++t) {
        const double a = 6.283185307179586476925 * t / S;
        twiddle_cos_.push_back(static_cast<float>(std::cos(a)));
        twiddle_sin_.push_back(static_cast<float>(std::sin(a)));
      }
    }
  }
  const std::size_t out = static_cast<std::size_t>(config_.output_dim);
  fc_w_ = named_weight(w, "fc.weight", out * static_cast<std::size_t>(config_.fc_input_dim()));
  fc_b_ = named_weight(w, "fc.bias", out);
}

void FastNet::polar_layer(const Layer& L, const float* x, const std::int32_t* knn, int k, int n, float* dst,
                          int stride) const {
  Scratch& s = scratch();
  const int C = L.out;
  const std::size_t C2 = 2 * static_cast<std::size_t>(C), nC = static_cast<std::size_t>(n) * static_cast<std::size_t>(C);
  s.y.resize(4 * nC + 2 * static_cast<std::size_t>(n));
  float* P = s.y.data();
  float* Q = P + nC;
  float* Z = Q + nC;
  float* q = Z + nC;
  float* cs = q + nC;
  const float* uw = L.uw.data();  // row d (input coordinate): U^T then W1^T
  const int in = L.in;            // (x, y, z) or (x, y, z, height): channels from z on are not turned
  for (int i = 0; i < n; ++i) {
    const float* xi = x + static_cast<std::ptrdiff_t>(i) * in;
    const float px = xi[0], py = xi[1];
    const float r = std::sqrt(px * px + py * py);
    float c = 1.f, sn = 0.f;
    if (!(r < 1e-12f)) {
      const float inv = 1.f / r;
      c = px * inv;
      sn = py * inv;
    }
    cs[2 * i] = c;
    cs[2 * i + 1] = sn;
    const float a = c * px + sn * py, b = c * py - sn * px;  // R_i x_i = (a, b, z, ...)
    const std::size_t o = static_cast<std::size_t>(i) * static_cast<std::size_t>(C);
    for (int ch = 0; ch < C; ++ch) {
      const float ux = uw[ch], uy = uw[C2 + static_cast<std::size_t>(ch)];
      const float wx = uw[C + ch], wy = uw[C2 + static_cast<std::size_t>(C + ch)];
      float z = 0.f, w = 0.f;
      for (int d = 2; d < in; ++d) {
        const std::size_t row = static_cast<std::size_t>(d) * C2;
        z += xi[d] * uw[row + static_cast<std::size_t>(ch)];
        w += xi[d] * uw[row + static_cast<std::size_t>(C + ch)];
      }
      P[o + static_cast<std::size_t>(ch)] = px * ux + py * uy;
      Q[o + static_cast<std::size_t>(ch)] = py * ux - px * uy;
      Z[o + static_cast<std::size_t>(ch)] = z;
      q[o + static_cast<std::size_t>(ch)] = a * wx + b * wy + w;
    }
  }
  const float slope = config_.leaky_relu_slope;
  const float* bias = L.bias.data();
  for (int i = 0; i < n; ++i) {
    const std::int32_t* nb = knn + static_cast<std::ptrdiff_t>(i) * k;
    const float c = cs[2 * i], sn = cs[2 * i + 1];
    float* m = dst + static_cast<std::ptrdiff_t>(i) * stride;
    for (int j = 0; j < k; ++j) {
      const std::size_t o = static_cast<std::size_t>(nb[j]) * static_cast<std::size_t>(C);
      for (int ch = 0; ch < C; ++ch) {
        const float v = c * P[o + static_cast<std::size_t>(ch)] + sn * Q[o + static_cast<std::size_t>(ch)] +
                        Z[o + static_cast<std::size_t>(ch)];
        m[ch] = (j == 0 || v > m[ch]) ? v : m[ch];
      }
    }
    const float* qi = q + static_cast<std::size_t>(i) * static_cast<std::size_t>(C);
    for (int ch = 0; ch < C; ++ch) {
      m[ch] = leaky(m[ch] - qi[ch] + bias[ch], slope);
    }
  }
}

void FastNet::fourier_magnitude(const float* grid, float* spectrum) const {
  // grid [S, R, C] (sector-major cells) -> spectrum [S/2+1, R, C], the magnitudes of the real
  // DFT along S, as model::fourier_magnitude.
  const int S = config_.layout_sectors, R = config_.layout_rings, C = config_.layout_width;
  const std::size_t RC = static_cast<std::size_t>(R) * static_cast<std::size_t>(C);
  Scratch& s = scratch();
  const int F = S / 2 + 1;
  // FourierPhase: after the F * R * C magnitudes, the real then the imaginary parts of the ring
  // pairs' scaled p = X_r(f) conj(X_r+1(f)), [P, R-1, C] each, f = 1 .. P.
  const int P = R > 1 ? config_.phase_frequencies() : 0;
  const std::size_t pairs = static_cast<std::size_t>(R - 1) * static_cast<std::size_t>(C);
  float* phase_re = spectrum + static_cast<std::size_t>(F) * RC;
  float* phase_im = phase_re + static_cast<std::size_t>(P) * pairs;
  for (int f = 0; f < F; ++f) {
    float* out = spectrum + static_cast<std::size_t>(f) * RC;
    s.re.assign(RC, 0.f);
    s.im.assign(RC, 0.f);
    for (int t = 0; t < S; ++t) {
      const float c = twiddle_cos_[static_cast<std::size_t>((f * t) % S)];
      const float sn = twiddle_sin_[static_cast<std::size_t>((f * t) % S)];
      const float* g = grid + static_cast<std::size_t>(t) * RC;
      for (std::size_t m = 0; m < RC; ++m) {
        s.re[m] += c * g[m];
        s.im[m] -= sn * g[m];
      }
    }
    for (std::size_t m = 0; m < RC; ++m) out[m] = std::sqrt(s.re[m] * s.re[m] + s.im[m] * s.im[m] + kFourierEpsilon);
    if (f < 1 || f > P) continue;
    const std::size_t base = static_cast<std::size_t>(f - 1) * pairs;
    const std::size_t next_ring = static_cast<std::size_t>(C);
    for (std::size_t m = 0; m < pairs; ++m) {  // ring r, channel c at m = r * C + c
      const float ar = s.re[m], ai = s.im[m], br = s.re[m + next_ring], bi = s.im[m + next_ring];
      const float pr = ar * br + ai * bi, pi = ai * br - ar * bi;
      const float scale = 1.f / std::sqrt(std::sqrt(pr * pr + pi * pi + kPhaseEpsilon));
      phase_re[base + m] = pr * scale;
      phase_im[base + m] = pi * scale;
    }
  }
}

void FastNet::edge_branch(const std::vector<Layer>& layers, const float* x0, const std::int32_t* knn, int k, int n,
                          float* out, int out_stride, const char* const* stage_names, StageClock* clock) const {
  Scratch& s = scratch();
  const float slope = config_.leaky_relu_slope;
  const float* x = x0;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const Layer& L = layers[l];
    const int C = L.out, C2 = 2 * L.out;
    const bool last = l + 1 == layers.size();
    std::vector<float>& next = (l % 2 == 0) ? s.a : s.b;
    float* dst;
    int stride;
    if (last) {
      dst = out;
      stride = out_stride;
    } else {
      next.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(C));
      dst = next.data();
      stride = C;
    }
    if (L.polar) {
      polar_layer(L, x, knn, k, n, dst, stride);
      x = dst;
      lap(clock, stage_names[std::min<std::size_t>(l, kStageNames - 1)]);
      continue;
    }
    s.y.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(C2));
    gemm(n, C2, L.in, x, L.uw.data(), s.y.data());  // [U x | W1 x] per node
    const float* Y = s.y.data();
    const float* b = L.bias.data();
    for (int i = 0; i < n; ++i) {
      const std::int32_t* nb = knn + static_cast<std::ptrdiff_t>(i) * k;
      float* m = dst + static_cast<std::ptrdiff_t>(i) * stride;
      const float* p0 = Y + static_cast<std::ptrdiff_t>(nb[0]) * C2;
      for (int c = 0; c < C; ++c) m[c] = p0[c];
      for (int j = 1; j < k; ++j) {
        const float* pj = Y + static_cast<std::ptrdiff_t>(nb[j]) * C2;
        for (int c = 0; c < C; ++c) m[c] = m[c] < pj[c] ? pj[c] : m[c];
      }
      const float* q = Y + static_cast<std::ptrdiff_t>(i) * C2 + C;
      for (int c = 0; c < C; ++c) {
        m[c] = leaky(m[c] - q[c] + b[c], slope);
      }
    }
    x = dst;
    lap(clock, stage_names[std::min<std::size_t>(l, kStageNames - 1)]);
  }
}

std::vector<float> FastNet::forward(const GraphInput& g, StageClock* clock) const {
  if (g.k_euclidean != config_.k_euclidean || g.k_eigen != config_.k_eigen)
    throw Error("dsc model: graph built with other k than the network's", Error::Kind::Internal);
  Scratch& s = scratch();
  const int n = g.num_nodes, D = netvlad_.dim();
  const std::size_t nD = static_cast<std::size_t>(n) * static_cast<std::size_t>(D);
  s.nodes.resize(std::max<std::size_t>(nD, 1));
  float* X = s.nodes.data();
  const std::size_t KD = netvlad_.output_dim();
  const int fc_in = config_.fc_input_dim();
  s.vlad.assign(static_cast<std::size_t>(fc_in), 0.f);  // [NetVLAD K*D | layout cells*width]
  float* V = s.vlad.data();
  if (n > 0) {
    const float* xe = g.euclidean.data();
    if (config_.has_max_height()) {
      // (x, y, z, height) rows, as DscNetImpl::euclidean_input.
      const std::size_t un = static_cast<std::size_t>(n);
      if (g.height.size() != un) throw Error("dsc model: graph built without heights", Error::Kind::Internal);
      s.input.resize(4 * un);
      for (std::size_t i = 0; i < un; ++i) {
        for (std::size_t d = 0; d < 3; ++d) s.input[4 * i + d] = g.euclidean[3 * i + d];
        s.input[4 * i + 3] = g.height[i];
      }
      xe = s.input.data();
    }
    static constexpr const char* kEuclidean[kStageNames] = {"euclidean 0", "euclidean 1", "euclidean 2", "euclidean 3+"};
    static constexpr const char* kEigen[kStageNames] = {"eigen 0", "eigen 1", "eigen 2", "eigen 3+"};
    edge_branch(euclidean_, xe, g.knn_euclidean.data(), g.k_euclidean, n, X, D, kEuclidean, clock);
    edge_branch(eigen_, g.eigen.data(), g.knn_eigen.data(), g.k_eigen, n, X + config_.euclidean_widths.back(), D,
                kEigen, clock);
  }
  netvlad_.forward(X, n, V);
  lap(clock, "netvlad");
  if (config_.has_layout()) {
    // Per node h = LeakyReLU(W x + b) [n, C], max per cell (an empty cell stays 0), L2-normalised.
    const int C = config_.layout_width;
    const bool fourier = config_.fourier_readout();
    if (fourier) s.pool.assign(static_cast<std::size_t>(config_.layout_cells()) * static_cast<std::size_t>(C), 0.f);
    float* Lv = fourier ? s.pool.data() : V + KD;  // the pooled grid
    if (n > 0) {
      s.y.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(C));
      float* H = s.y.data();
      for (int i = 0; i < n; ++i) std::copy(layout_b_.begin(), layout_b_.end(), H + static_cast<std::ptrdiff_t>(i) * C);
      gemm(n, C, D, X, layout_wt_.data(), H, 1.f);
      const float slope = config_.leaky_relu_slope;
      std::vector<char>& seen = s.seen;
      seen.assign(static_cast<std::size_t>(config_.layout_cells()), 0);
      for (int i = 0; i < n; ++i) {
        const int cell = layout_cell(g.euclidean[3 * static_cast<std::size_t>(i)],
                                     g.euclidean[3 * static_cast<std::size_t>(i) + 1], config_);
        const float* h = H + static_cast<std::ptrdiff_t>(i) * C;
        float* o = Lv + static_cast<std::ptrdiff_t>(cell) * C;
        const bool first = !seen[static_cast<std::size_t>(cell)];
        seen[static_cast<std::size_t>(cell)] = 1;
        for (int c = 0; c < C; ++c) {
          const float a = leaky(h[c], slope);
          if (first || a > o[c]) o[c] = a;
        }
      }
    }
    lap(clock, "layout pooling");
    if (fourier) fourier_magnitude(s.pool.data(), V + KD);
    l2_normalize(V + KD, static_cast<std::size_t>(config_.layout_output_dim()));
    lap(clock, "layout readout");
  }
  std::vector<float> out(fc_b_);
  cblas_sgemv(CblasRowMajor, CblasNoTrans, config_.output_dim, fc_in, 1.f, fc_w_.data(), fc_in, V, 1, 1.f, out.data(), 1);
  l2_normalize(out.data(), out.size());
  lap(clock, "fc");
  return out;
}

}  // namespace dsc::model
