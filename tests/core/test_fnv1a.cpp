// FNV-1a: the published 64-bit test vectors, and the file-format basis kept for old files.
#include <gtest/gtest.h>

#include <string>
#include <string_view>

#include "dsc/fnv1a.hpp"

TEST(Fnv1a, PublishedTestVectors) {
  EXPECT_EQ(dsc::fnv1a(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(dsc::fnv1a("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(dsc::fnv1a("foobar"), 0x85944171f73967e8ull);
  const std::string s = "foobar";
  EXPECT_EQ(dsc::fnv1a(std::string_view(s).substr(0, 3)), dsc::fnv1a("foo"));
}

TEST(Fnv1a, ChainsAndTakesTheFileBasis) {
  // Hashing in two pieces, passing the first hash as the basis, is hashing the whole.
  EXPECT_EQ(dsc::fnv1a("bar", dsc::fnv1a("foo")), dsc::fnv1a("foobar"));
  EXPECT_EQ(dsc::fnv1a("", dsc::kFnv1aBasisFileV1), 1469598103934665603ull);
  EXPECT_NE(dsc::fnv1a("x", dsc::kFnv1aBasisFileV1), dsc::fnv1a("x"));
}
