// L2 distance between descriptor vectors: exact values on hand-made vectors, every length class
// of the four-way unrolled loop (a multiple of 4, a remainder, shorter than 4, empty).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dsc/distance.hpp"

TEST(Distance, ExactOnHandMadeVectors) {
  const std::vector<float> a{3.f, 0.f, 0.f, 0.f}, b{0.f, 4.f, 0.f, 0.f};
  EXPECT_EQ(dsc::l2_squared(a.data(), b.data(), 4), 25.0);
  EXPECT_EQ(dsc::l2_distance(a.data(), b.data(), 4), 5.0);
  // Seven values: one unrolled block and a remainder of three. Differences 1, -2, ..., 7.
  const std::vector<float> x{1, 0, 3, 0, 5, 0, 7}, y{0, 2, 0, 4, 0, 6, 0};
  EXPECT_EQ(dsc::l2_squared(x.data(), y.data(), 7), 140.0);  // 1 + 4 + ... + 49
  EXPECT_EQ(dsc::l2_distance(x.data(), y.data(), 7), std::sqrt(140.0));
  // Shorter than one block, and the remainder alone.
  EXPECT_EQ(dsc::l2_squared(x.data(), y.data(), 3), 14.0);
  EXPECT_EQ(dsc::l2_squared(x.data() + 4, y.data() + 4, 3), 110.0);  // 25 + 36 + 49
  EXPECT_EQ(dsc::l2_squared(x.data(), y.data(), 0), 0.0);
}

TEST(Distance, SymmetricZeroOnItselfAndEqualToThePlainSum) {
  std::vector<float> a(256), b(256);
  for (int i = 0; i < 256; ++i) {
    a[i] = 0.0625f * static_cast<float>(i % 17) - 0.5f;
    b[i] = 0.03125f * static_cast<float>((i * 7) % 23) - 0.25f;
  }
  EXPECT_EQ(dsc::l2_squared(a.data(), a.data(), 256), 0.0);
  EXPECT_EQ(dsc::l2_squared(a.data(), b.data(), 256), dsc::l2_squared(b.data(), a.data(), 256));
  double ref = 0;  // the plain sum: every value here is exact in double, so the order does not matter
  for (int i = 0; i < 256; ++i) ref += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  EXPECT_EQ(dsc::l2_squared(a.data(), b.data(), 256), ref);
  // One float ulp apart at 1e4 (2^-10): the squared difference 2^-20 comes out exactly.
  const std::vector<float> big{1e4f, 1e4f}, near{1e4f, 1e4f + 0.0009765625f};
  EXPECT_EQ(dsc::l2_squared(big.data(), near.data(), 2), 0.0009765625 * 0.0009765625);
}
