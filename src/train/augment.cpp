// Augmentation on segment features: yaw rotation, a 30 degree occlusion, centroid jitter,
// segment dropout.
// Eigenvalues are invariant to rotation; occlusion only clears mask bits; the network consumes
// node sets, so a rotated centroid need not fall in the segment it is stored in.
#include <cmath>

#include "dsc/error.hpp"
#include "dsc/train.hpp"

namespace dsc::train {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double wrap_2pi(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0 ? a + kTwoPi : a;
}
}  // namespace

std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) {
  std::uint64_t state = a;
  std::uint64_t h = splitmix64(state);
  for (std::uint64_t v : {b, c, d}) {
    state ^= v + 0x632BE59BD9B4E019ULL + (h << 6) + (h >> 2);
    h = splitmix64(state);
  }
  return h;
}

void rotate_yaw(SegmentFeatures& f, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const std::size_t S = static_cast<std::size_t>(f.num_segments());
  for (std::size_t i = 0; i < S; ++i) {
    const double x = f.centroids[3 * i], y = f.centroids[3 * i + 1];
    f.centroids[3 * i] = static_cast<float>(c * x - s * y);
    f.centroids[3 * i + 1] = static_cast<float>(s * x + c * y);
  }
}

int occlude_sector(SegmentFeatures& f, double start, double width) {
  const double s0 = wrap_2pi(start);
  int dropped = 0;
  const std::size_t S = static_cast<std::size_t>(f.num_segments());
  for (std::size_t i = 0; i < S; ++i) {
    if (!f.mask[i]) continue;
    const double az = wrap_2pi(std::atan2(static_cast<double>(f.centroids[3 * i + 1]),
                                          static_cast<double>(f.centroids[3 * i])));
    if (wrap_2pi(az - s0) < width) {
      f.mask[i] = 0;
      ++dropped;
    }
  }
  return dropped;
}

int drop_segments(SegmentFeatures& f, double rate, std::uint64_t seed) {
  if (!(rate >= 0.0 && rate <= 1.0)) throw Error("segment dropout rate must be in [0, 1]");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int dropped = 0;
  for (auto& m : f.mask) {
    // One draw per node, valid or not, so the outcome of a node does not depend on the others.
    const bool drop = unit(rng) < rate;
    if (m && drop) {
      m = 0;
      ++dropped;
    }
  }
  return dropped;
}

AugmentParams augment(SegmentFeatures& f, const AugmentConfig& config, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  AugmentParams p;
  // Draw every variable every time so that one switch does not shift the others' streams.
  const double u_yaw = unit(rng), yaw = (unit(rng) - 0.5) * kTwoPi * (config.yaw_max_deg / 180.0);
  const double u_occ = unit(rng), occ = unit(rng) * kTwoPi;
  const std::uint64_t jitter_seed = rng();
  const double u_drop = unit(rng), drop_rate = unit(rng) * config.dropout_max;
  const std::uint64_t drop_seed = rng();
  if (u_yaw < config.yaw_probability) {
    p.yaw = yaw;
    rotate_yaw(f, yaw);
  }
  if (config.jitter_sigma > 0) {
    std::mt19937_64 jr(jitter_seed);
    std::normal_distribution<float> n(0.f, static_cast<float>(config.jitter_sigma));
    for (std::size_t i = 0; i < f.mask.size(); ++i)
      if (f.mask[i])
        for (std::size_t k = 0; k < 3; ++k) f.centroids[3 * i + k] += n(jr);
  }
  if (u_occ < config.occlusion_probability) {
    p.occluded = true;
    p.occlusion_start = occ;
    p.dropped = occlude_sector(f, occ, config.occlusion_width_deg * kTwoPi / 360.0);
  }
  if (u_drop < config.dropout_probability) {
    p.dropout_rate = drop_rate;
    p.dropped += drop_segments(f, drop_rate, drop_seed);
  }
  return p;
}

FeatureAblation feature_ablation_from_string(const std::string& s) {
  if (s == "none") return FeatureAblation::None;
  if (s == "yaw-invariant") return FeatureAblation::YawInvariant;
  if (s == "no-eigen") return FeatureAblation::NoEigen;
  throw Error("unknown feature ablation '" + s + "' (none | yaw-invariant | no-eigen)");
}

void apply_ablation(SegmentFeatures& f, FeatureAblation a) {
  const std::size_t S = static_cast<std::size_t>(f.num_segments());
  for (std::size_t i = 0; i < S; ++i) {
    if (a == FeatureAblation::YawInvariant) {
      const float x = f.centroids[3 * i], y = f.centroids[3 * i + 1];
      f.centroids[3 * i] = std::sqrt(x * x + y * y);
      f.centroids[3 * i + 1] = 0.f;
    } else if (a == FeatureAblation::NoEigen) {
      for (std::size_t k = 0; k < 3; ++k) f.eigenvalues[3 * i + k] = 1.f;
    }
  }
}

void apply_ablation(SequenceFeatures& seq, FeatureAblation a) {
  if (a == FeatureAblation::None) return;
  for (auto& f : seq.frames) apply_ablation(f, a);
}

}  // namespace dsc::train
