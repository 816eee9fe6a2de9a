// LiDAR-Iris (Wang et al., IROS 2020), written from the paper. See docs/baselines.md.
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "dsc/baselines.hpp"
#include "polar.hpp"

namespace dsc {

using namespace baselines_detail;

namespace {

int words16(const LidarIrisConfig& c) { return (c.num_radial * c.num_scales + 15) / 16; }

void check_iris(const LidarIrisConfig& c, const Descriptor& d) {
  const int A = c.num_angular, W16 = words16(c);
  check_shape(d, "iris", static_cast<std::uint32_t>(A), static_cast<std::uint32_t>(2 * W16),
              static_cast<std::size_t>(A) * 2 * W16, static_cast<std::size_t>(c.num_radial),
              static_cast<std::size_t>(A) * W16 + A);
}

// The bit planes of a descriptor, W64 words per angular column.
struct IrisBits {
  int w64 = 0;
  std::vector<std::uint64_t> re, im, mask;
  std::vector<float> signature;
};

}  // namespace

LidarIris::LidarIris(LidarIrisConfig config) : config_(config) {
  const auto& c = config_;
  if (c.num_radial < 1 || c.num_angular < 2 || c.num_layers < 1 || c.num_layers > 8 ||
      c.num_scales < 1 || !(c.max_radius > 0.0) || !(c.layer_height > 0.0) ||
      !(c.min_wavelength > 0.0) || !(c.wavelength_mult > 0.0) || !(c.sigma_on_f > 0.0) ||
      c.sigma_on_f >= 1.0 || c.coarse_candidates < 1 || c.refine_radius < 0 || c.candidates < 1)
    throw Error("LidarIrisConfig: sizes must be > 0 (num_layers <= 8), 0 < sigma_on_f < 1, "
                "refine_radius >= 0");
  // Log-Gabor transfer functions over the DFT bins of a row: positive frequencies only (the
  // response is analytic: real and imaginary parts are the even and odd filters), DC 0.
  const int A = c.num_angular;
  filters_.assign(static_cast<std::size_t>(c.num_scales) * A, 0.0);
  const double log_sigma = std::log(c.sigma_on_f);
  for (int s = 0; s < c.num_scales; ++s) {
    const double f0 = 1.0 / (c.min_wavelength * std::pow(c.wavelength_mult, s));
    for (int k = 1; k <= A / 2; ++k) {
      const double f = double(k) / A;
      const double l = std::log(f / f0);
      filters_[static_cast<std::size_t>(s) * A + k] = std::exp(-(l * l) / (2.0 * log_sigma * log_sigma));
    }
  }
}

std::vector<std::uint8_t> LidarIris::code_image(const PointCloud& cloud) const {
  const auto& c = config_;
  const int R = c.num_radial, A = c.num_angular, L = c.num_layers;
  std::vector<std::uint8_t> image(static_cast<std::size_t>(R) * A, 0);
  const float max_r = static_cast<float>(c.max_radius);
  const float radial_scale = static_cast<float>(R / c.max_radius);
  const float angular_scale = static_cast<float>(A / (2.0 * kPi));
  const float z0 = static_cast<float>(c.z_min), inv_h = static_cast<float>(1.0 / c.layer_height);
  for (const auto& p : cloud.points) {
    const float r = std::sqrt(p.x * p.x + p.y * p.y);
    if (!(r < max_r)) continue;  // also drops NaN
    const int row = std::min(static_cast<int>(r * radial_scale), R - 1);
    const int col = std::min(static_cast<int>(fast_azimuth(p.x, p.y) * angular_scale), A - 1);
    const float zl = (p.z - z0) * inv_h;
    const int layer = zl > 0.f ? static_cast<int>(std::min(zl, float(L - 1))) : 0;  // NaN: 0
    image[static_cast<std::size_t>(row) * A + col] |= static_cast<std::uint8_t>(1u << layer);
  }
  return image;
}

Descriptor LidarIris::describe(const PointCloud& cloud) const {
  const auto& c = config_;
  const int R = c.num_radial, A = c.num_angular, NS = c.num_scales;
  const int W16 = words16(c), W64 = (W16 + 3) / 4;
  const std::vector<std::uint8_t> image = code_image(cloud);

  std::vector<std::uint64_t> re(static_cast<std::size_t>(A) * W64, 0), im(re.size(), 0),
      mask(re.size(), 0);
  std::vector<float> signature(A, 0.f), key(R, 0.f);
  Eigen::FFT<double> fft;
  std::vector<double> row(A);
  std::vector<std::complex<double>> spectrum, filtered(A), response;
  for (int r = 0; r < R; ++r) {
    const std::uint8_t* code = image.data() + static_cast<std::size_t>(r) * A;
    int bits = 0;
    for (int j = 0; j < A; ++j) {
      const int b = popcount64(code[j]);
      bits += b;
      signature[j] += float(b);
      row[j] = code[j];
    }
    key[r] = static_cast<float>(double(bits) / (double(A) * c.num_layers));
    if (bits == 0) continue;  // zero response everywhere: every bit masked
    fft.fwd(spectrum, row);
    for (int s = 0; s < NS; ++s) {
      const double* g = filters_.data() + static_cast<std::size_t>(s) * A;
      for (int k = 0; k < A; ++k) filtered[k] = spectrum[k] * g[k];
      fft.inv(response, filtered);
      const int bit = r * NS + s;
      const int word = bit / 64;
      const std::uint64_t m = std::uint64_t{1} << (bit % 64);
      for (int j = 0; j < A; ++j) {
        const std::size_t at = static_cast<std::size_t>(j) * W64 + word;
        if (response[j].real() > 0) re[at] |= m;
        if (response[j].imag() > 0) im[at] |= m;
        if (std::abs(response[j]) >= c.mask_threshold) mask[at] |= m;
      }
    }
  }

  auto pack = [&](const std::vector<std::uint64_t>& words, int j, float* out) {
    for (int w = 0; w < W16; ++w)
      out[w] = static_cast<float>((words[static_cast<std::size_t>(j) * W64 + w / 4] >> (16 * (w % 4))) & 0xFFFFu);
  };
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(A);
  d.cols = static_cast<std::uint32_t>(2 * W16);
  d.values.assign(static_cast<std::size_t>(A) * 2 * W16, 0.f);
  d.aux.assign(static_cast<std::size_t>(A) * W16 + A, 0.f);
  for (int j = 0; j < A; ++j) {
    pack(re, j, d.values.data() + static_cast<std::size_t>(j) * 2 * W16);
    pack(im, j, d.values.data() + static_cast<std::size_t>(j) * 2 * W16 + W16);
    pack(mask, j, d.aux.data() + static_cast<std::size_t>(j) * W16);
  }
  std::copy(signature.begin(), signature.end(), d.aux.begin() + static_cast<std::ptrdiff_t>(A) * W16);
  d.key = std::move(key);
  return d;
}

namespace {

// 16 bits a float -> 64-bit words, W16 floats per column into W64 words per column.
void unpack_columns(const float* src, std::size_t stride, int A, int W16, int W64,
                    std::uint64_t* out) {
  for (int j = 0; j < A; ++j) {
    const float* f = src + static_cast<std::size_t>(j) * stride;
    std::uint64_t* w = out + static_cast<std::size_t>(j) * W64;
    for (int k = 0; k < W64; ++k) {
      std::uint64_t word = 0;
      for (int q = 0; q < 4 && 4 * k + q < W16; ++q)
        word |= static_cast<std::uint64_t>(static_cast<std::uint32_t>(f[4 * k + q])) << (16 * q);
      w[k] = word;
    }
  }
}

IrisBits unpack(const Descriptor& d, int A, int W16) {
  IrisBits b;
  b.w64 = (W16 + 3) / 4;
  const std::size_t n = static_cast<std::size_t>(A) * b.w64;
  b.re.resize(n);
  b.im.resize(n);
  b.mask.resize(n);
  unpack_columns(d.values.data(), 2 * W16, A, W16, b.w64, b.re.data());
  unpack_columns(d.values.data() + W16, 2 * W16, A, W16, b.w64, b.im.data());
  unpack_columns(d.aux.data(), W16, A, W16, b.w64, b.mask.data());
  b.signature.assign(d.aux.begin() + static_cast<std::ptrdiff_t>(A) * W16, d.aux.end());
  return b;
}

// Mismatching / valid bit ratio at one shift (column j of a against column j - s of b), NaN
// where no bit is valid in both.
DSC_POPCNT_CLONES
double hamming(const IrisBits& a, const IrisBits& b, int A, int s) {
  const int W = a.w64;
  long mismatch = 0, valid = 0;
  for (int j = 0; j < A; ++j) {
    const int jb = j >= s ? j - s : j - s + A;
    const std::uint64_t* ra = a.re.data() + static_cast<std::size_t>(j) * W;
    const std::uint64_t* ia = a.im.data() + static_cast<std::size_t>(j) * W;
    const std::uint64_t* ma = a.mask.data() + static_cast<std::size_t>(j) * W;
    const std::uint64_t* rb = b.re.data() + static_cast<std::size_t>(jb) * W;
    const std::uint64_t* ib = b.im.data() + static_cast<std::size_t>(jb) * W;
    const std::uint64_t* mb = b.mask.data() + static_cast<std::size_t>(jb) * W;
    for (int w = 0; w < W; ++w) {
      const std::uint64_t m = ma[w] & mb[w];
      mismatch += __builtin_popcountll((ra[w] ^ rb[w]) & m) + __builtin_popcountll((ia[w] ^ ib[w]) & m);
      valid += __builtin_popcountll(m);
    }
  }
  return valid ? double(mismatch) / (2.0 * double(valid)) : std::numeric_limits<double>::quiet_NaN();
}


}  // namespace

double LidarIris::distance_at_shift(const Descriptor& a, const Descriptor& b, int shift) const {
  const int A = config_.num_angular, W16 = words16(config_);
  check_iris(config_, a);
  check_iris(config_, b);
  const double h = hamming(unpack(a, A, W16), unpack(b, A, W16), A, wrap(shift, A));
  return std::isnan(h) ? 1.0 : h;
}

std::pair<double, int> LidarIris::distance(const Descriptor& a, const Descriptor& b) const {
  const auto& c = config_;
  const int A = c.num_angular, W16 = words16(c);
  check_iris(c, a);
  check_iris(c, b);
  const IrisBits ba = unpack(a, A, W16), bb = unpack(b, A, W16);

  std::vector<int> shifts;
  if (c.full_search || c.coarse_candidates * (2 * c.refine_radius + 1) >= A) {
    shifts.resize(A);
    std::iota(shifts.begin(), shifts.end(), 0);
  } else {
    // Coarse: the shifts where the per-column occupancy signatures align best (local minima of
    // their circular L2 difference), refined within +-refine_radius.
    // |a - b shifted by s|^2 = |a|^2 + |b|^2 - 2 corr(s), corr(s) = sum_j a[j] b[j - s] =
    // IDFT(DFT(a) conj(DFT(b)))[s].
    Eigen::FFT<double> fft;
    std::vector<double> sa(ba.signature.begin(), ba.signature.end());
    std::vector<double> sb(bb.signature.begin(), bb.signature.end());
    std::vector<std::complex<double>> fa, fb;
    fft.fwd(fa, sa);
    fft.fwd(fb, sb);
    for (int k = 0; k < A; ++k) fa[k] *= std::conj(fb[k]);
    std::vector<double> corr;
    fft.inv(corr, fa);
    double energy = 0.0;
    for (int j = 0; j < A; ++j) energy += sa[j] * sa[j] + sb[j] * sb[j];
    std::vector<double> diff(A);
    for (int s = 0; s < A; ++s) diff[s] = energy - 2.0 * corr[s];
    std::vector<int> minima;
    for (int s = 0; s < A; ++s)
      if (diff[s] <= diff[wrap(s - 1, A)] && diff[s] <= diff[wrap(s + 1, A)]) minima.push_back(s);
    std::stable_sort(minima.begin(), minima.end(), [&](int x, int y) { return diff[x] < diff[y]; });
    if (minima.size() > static_cast<std::size_t>(c.coarse_candidates))
      minima.resize(c.coarse_candidates);
    for (int s0 : minima)
      for (int i = -c.refine_radius; i <= c.refine_radius; ++i) shifts.push_back(wrap(s0 + i, A));
    std::sort(shifts.begin(), shifts.end());
    shifts.erase(std::unique(shifts.begin(), shifts.end()), shifts.end());
  }

  return best_shift(shifts, [&](int s) { return hamming(ba, bb, A, s); });
}

double LidarIris::similarity(const Descriptor& a, const Descriptor& b) const {
  return -distance(a, b).first;
}

std::optional<double> LidarIris::relative_yaw(const Descriptor& a, const Descriptor& b) const {
  return shift_to_yaw(distance(a, b).second, config_.num_angular);
}

}  // namespace dsc
