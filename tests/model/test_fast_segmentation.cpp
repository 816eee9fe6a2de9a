// The fast azimuth of src/features/segmentation.cpp (polynomial atan with an exact fallback near
// sector edges) must assign every point to the same bin as the reference double atan2.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/segmentation.hpp"
#include "test_data.hpp"

namespace {

// The reference implementation (as first written in src/features, with std::atan2).
std::int32_t reference_segment_of(float xf, float yf, const dsc::SegmentationConfig& c) {
  const double x = xf, y = yf;
  if (!std::isfinite(x) || !std::isfinite(y)) return dsc::kNoSegment;
  const double lambda = std::sqrt(x * x + y * y);
  if (lambda > c.max_range) return dsc::kNoSegment;
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  double theta = std::atan2(y, x);
  if (theta < 0.0) theta += kTwoPi;
  int ring = static_cast<int>(std::floor(lambda * c.num_rings / c.max_range));
  int sector = static_cast<int>(std::floor(theta / kTwoPi * c.num_sectors));
  if (ring >= c.num_rings) ring = c.num_rings - 1;
  if (sector >= c.num_sectors) sector = c.num_sectors - 1;
  return sector * c.num_rings + ring;
}

void expect_same(float x, float y, const dsc::SegmentationConfig& c, int& mismatches) {
  if (dsc::segment_of(x, y, c) != reference_segment_of(x, y, c)) {
    if (++mismatches < 10) ADD_FAILURE() << "point (" << x << ", " << y << ")";
  }
}

TEST(FastSegmentation, SameBinsAsReferenceOnRandomPoints) {
  std::mt19937_64 g(1);
  int mismatches = 0;
  for (int grid : {0, 1, 2}) {
    dsc::SegmentationConfig c;
    if (grid == 1) c.num_sectors = 360, c.num_rings = 7, c.max_range = 80.0;
    if (grid == 2) c.num_sectors = 4096, c.num_rings = 3, c.max_range = 5.0;
    for (int i = 0; i < 300000; ++i) {
      const double scale = std::ldexp(1.0, static_cast<int>(g() % 14) - 6);  // 1/64 .. 128 m
      const float x = static_cast<float>((static_cast<double>(g() >> 11) * 0x1.0p-53 * 2 - 1) * scale);
      const float y = static_cast<float>((static_cast<double>(g() >> 11) * 0x1.0p-53 * 2 - 1) * scale);
      expect_same(x, y, c, mismatches);
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(FastSegmentation, SameBinsAsReferenceNextToEveryEdge) {
  int mismatches = 0;
  for (int Ns : {60, 7, 360}) {
    dsc::SegmentationConfig c;
    c.num_sectors = Ns;
    for (int s = 0; s < Ns; ++s)
      for (double r : {0.3, 5.0, 37.0, 59.9}) {
        const double th = 6.283185307179586 * s / Ns;
        float x = static_cast<float>(r * std::cos(th)), y = static_cast<float>(r * std::sin(th));
        // The float neighbours of the edge point, a few ulps each way in both coordinates.
        for (int dx = -3; dx <= 3; ++dx)
          for (int dy = -3; dy <= 3; ++dy) {
            float px = x, py = y;
            for (int k = 0; k < std::abs(dx); ++k) px = std::nextafter(px, dx > 0 ? 1e9f : -1e9f);
            for (int k = 0; k < std::abs(dy); ++k) py = std::nextafter(py, dy > 0 ? 1e9f : -1e9f);
            expect_same(px, py, c, mismatches);
          }
      }
    // Next to every ring edge (and Lmax), along a few directions.
    for (int j = 0; j <= c.num_rings; ++j)
      for (double th : {0.1234, 1.9, 4.4}) {
        const double r = c.max_range * j / c.num_rings;
        float x = static_cast<float>(r * std::cos(th)), y = static_cast<float>(r * std::sin(th));
        for (int k = 0; k < 8; ++k) {
          expect_same(x, y, c, mismatches);
          expect_same(std::nextafter(x, 1e9f), y, c, mismatches);
          x = std::nextafter(x, -1e9f);
          y = std::nextafter(y, -1e9f);
        }
      }
    // The axes, signed zeros and the origin.
    for (float v : {0.f, -0.f, 1.f, -1.f, 1e-30f, -1e-30f, 59.f, -59.f})
      for (float w : {0.f, -0.f, 2.f, -2.f, 1e-30f, -1e-30f}) {
        expect_same(v, w, c, mismatches);
        expect_same(w, v, c, mismatches);
      }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(FastSegmentation, SameBinsAsReferenceOnRealScans) {
  DSC_REQUIRE_SHARED_DATA();
  int mismatches = 0, points = 0;
  const dsc::SegmentationConfig c;
  for (const char* f : {"000000", "000001", "000015", "000094", "000198"}) {
    const auto path = dsc::test::shared_data() / "kitti/sequences/00/velodyne" / (std::string(f) + ".bin");
    const std::string bytes = dsc::read_file(path);
    std::vector<float> v(bytes.size() / 4);
    std::memcpy(v.data(), bytes.data(), v.size() * 4);
    for (std::size_t i = 0; i + 3 < v.size(); i += 4, ++points) expect_same(v[i], v[i + 1], c, mismatches);
  }
  EXPECT_GT(points, 500000);
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
