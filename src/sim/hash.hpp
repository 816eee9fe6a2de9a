#pragma once
// Counter-based randomness: every random draw of the world is a pure function of its inputs.
#include <cmath>
#include <cstdint>

namespace dsc::sim::detail {

inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
inline std::uint64_t hash(std::uint64_t a) { return mix64(a); }
template <typename... Rest>
inline std::uint64_t hash(std::uint64_t a, std::uint64_t b, Rest... rest) {
  return hash(mix64(a) ^ (b + 0x632BE59BD9B4E019ull), static_cast<std::uint64_t>(rest)...);
}
// Uniform in [0, 1).
inline double to01(std::uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }
template <typename... Args>
inline double u01(Args... args) { return to01(hash(static_cast<std::uint64_t>(args)...)); }
inline std::uint64_t key(std::int64_t v) { return static_cast<std::uint64_t>(v); }

// Small fast generator for per-frame sensor noise (xoshiro256**).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    for (auto& v : s_) { seed = mix64(seed); v = seed; }
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3]; s_[2] ^= t; s_[3] = rotl(s_[3], 45);
    return r;
  }
  float uniform() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  // Approximately standard normal from one draw: the sum of four 16-bit uniforms, scaled to unit
  // variance (Irwin-Hall; tails cut at +-3.46 sigma, plenty for range noise).
  float normal_fast() {
    const std::uint64_t r = next();
    const float s = static_cast<float>((r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48));
    return (s * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
  }
  // Standard normal (Box-Muller, one value per call).
  float normal() {
    const float u1 = (static_cast<float>(next() >> 40) + 1.0f) * (1.0f / 16777217.0f);
    const float u2 = uniform();
    return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.2831853f * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace dsc::sim::detail
