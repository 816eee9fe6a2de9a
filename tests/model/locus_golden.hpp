#pragma once
// Golden Locus descriptors (4096 values) in the tests: eight samples (every 512th value) and the
// sums of the even and the odd values, printed as constants and checked against them; the
// shipped model's constants belong to one model file, named by its FNV-1a hash.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/atomic_file.hpp"
#include "dsc/fnv1a.hpp"
#include "test_data.hpp"

namespace dsc::test {

inline std::filesystem::path shipped_locus_model() { return source_dir() / "models/locus.dscm"; }
inline std::string shipped_locus_hash() { return hex16(fnv1a(read_file(shipped_locus_model()))); }

inline void print_locus_golden(const char* name, const std::vector<float>& d) {
  double s0 = 0, s1 = 0;
  for (std::size_t i = 0; i < d.size(); ++i) (i % 2 ? s1 : s0) += d[i];
  std::printf("constexpr float %s[8] = {", name);
  for (int i = 0; i < 8; ++i) std::printf("%s%.9gf", i ? ", " : "", d[i * 512]);
  std::printf("};\nconstexpr double %sSums[2] = {%.10f, %.10f};\n", name, s0, s1);
}

inline void expect_locus_golden(const std::vector<float>& d, const float (&values)[8], const double (&sums)[2]) {
  ASSERT_EQ(d.size(), 4096u);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(d[i * 512], values[i], 1e-6) << i;
  double s0 = 0, s1 = 0;
  for (std::size_t i = 0; i < d.size(); ++i) (i % 2 ? s1 : s0) += d[i];
  EXPECT_NEAR(s0, sums[0], 1e-5);
  EXPECT_NEAR(s1, sums[1], 1e-5);
}

}  // namespace dsc::test

// Skips the test when models/locus.dscm is not the file the constants were recorded from.
#define DSC_REQUIRE_LOCUS_MODEL(hash)                                                                  \
  do {                                                                                                 \
    const std::string dsc_model_hash_ = dsc::test::shipped_locus_hash();                              \
    if (dsc_model_hash_ != (hash))                                                                     \
      GTEST_SKIP() << "models/locus.dscm (FNV-1a " << dsc_model_hash_                                  \
                   << ") is not the model the golden descriptor was recorded from (" << (hash)        \
                   << "): regenerate the constants (command above kGoldenModel)";                     \
  } while (0)
