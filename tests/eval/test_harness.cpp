// The harness with a fake method and a fake source: every frame described once per method, the
// cache answers the second run, scores go through similarity().
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/harness.hpp"
#include "dsc/fnv1a.hpp"
#include "fakes.hpp"
#include "test_data.hpp"

using namespace dsc::eval;

using dsc::test::FakeMethod;
using dsc::test::FakeSource;

TEST(Harness, DescriptorFileRoundTripAndCorruption) {
  const auto dir = dsc::test::temp_dir("desc_file");
  dsc::Descriptor d;
  d.rows = 2;
  d.cols = 3;
  d.values = {1, 2, 3, 4, 5, 6};
  d.key = {0.5f};
  write_descriptor(dir / "a.desc", d);
  const auto r = read_descriptor(dir / "a.desc");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->rows, 2u);
  EXPECT_EQ(r->cols, 3u);
  EXPECT_EQ(r->values, d.values);
  EXPECT_EQ(r->key, d.key);
  EXPECT_TRUE(r->aux.empty());
  EXPECT_FALSE(read_descriptor(dir / "absent.desc"));
  std::string bytes = dsc::read_file(dir / "a.desc");
  bytes[bytes.size() / 2] ^= 0x10;
  dsc::write_file_atomic(dir / "b.desc", bytes);
  EXPECT_FALSE(read_descriptor(dir / "b.desc"));  // checksum
  dsc::write_file_atomic(dir / "c.desc", bytes.substr(0, 20));
  EXPECT_FALSE(read_descriptor(dir / "c.desc"));
}

TEST(Harness, CacheEntriesHaveTheirOwnMagicAndOlderEntriesAreRead) {
  const auto dir = dsc::test::temp_dir("desc_magic");
  dsc::Descriptor d;
  d.rows = 1;
  d.cols = 2;
  d.values = {7, 8};
  write_descriptor(dir / "new.desc", d);
  const std::string bytes = dsc::read_file(dir / "new.desc");
  EXPECT_EQ(bytes.substr(0, 4), "DSCC");  // not `dsc describe`'s "DSCD"
  // An entry written before: magic "DSCD", the same layout, its checksum over its own bytes.
  auto relabel = [&](const char* magic) {
    std::string old = std::string(magic, 4) + bytes.substr(4, bytes.size() - 12);
    const std::uint64_t check = dsc::fnv1a(old);
    old.append(reinterpret_cast<const char*>(&check), 8);
    return old;
  };
  dsc::write_file_atomic(dir / "old.desc", relabel("DSCD"));
  const auto r = read_descriptor(dir / "old.desc");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->values, d.values);
  dsc::write_file_atomic(dir / "other.desc", relabel("DSCX"));
  EXPECT_FALSE(read_descriptor(dir / "other.desc"));
}

TEST(Harness, DescribesOnceAndHitsTheCacheOnTheSecondRun) {
  const auto dir = dsc::test::temp_dir("cache");
  FakeSource source(10);
  auto method = std::make_shared<FakeMethod>();
  auto method2 = std::make_shared<FakeMethod>();
  std::vector<MethodEntry> methods{{"fake", method, fingerprint("cfg=1")}, {"fake2", method2, fingerprint("x")}};
  DescribeOptions opt;
  opt.cache_dir = dir;
  opt.threads = 2;
  DescribeStats st;
  std::size_t last_done = 0;
  auto res = describe_frames(source, "", methods, {1, 3, 4, 8}, opt,
                             [&](std::size_t done, std::size_t total, const std::string&) {
                               EXPECT_EQ(total, 4u);
                               EXPECT_GT(done, last_done);
                               last_done = done;
                             },
                             &st);
  EXPECT_EQ(last_done, 4u);
  EXPECT_EQ(source.loads.load(), 4);  // each frame loaded once for both methods
  EXPECT_EQ(method->calls.load(), 4);
  EXPECT_EQ(method2->calls.load(), 4);
  EXPECT_EQ(st.methods[0].computed, 4u);
  EXPECT_EQ(st.methods[0].cached, 0u);
  ASSERT_EQ(res[0].size(), 10u);
  EXPECT_TRUE(res[0][0].empty());
  EXPECT_FLOAT_EQ(res[0][8].values[0], 8.f);
  EXPECT_FLOAT_EQ(res[1][3].values[0], 3.f);

  // Second run: all from the cache.
  res = describe_frames(source, "", methods, {1, 3, 4, 8}, opt, {}, &st);
  EXPECT_EQ(source.loads.load(), 4);
  EXPECT_EQ(method->calls.load(), 4);
  EXPECT_EQ(st.methods[0].cached, 4u);
  EXPECT_EQ(st.loaded, 0u);
  EXPECT_FLOAT_EQ(res[0][4].values[0], 4.f);
  EXPECT_EQ(res[0][4].aux, std::vector<float>{1.f});

  // Another configuration fingerprint or a perturbation is another cache entry.
  methods[0].fingerprint = fingerprint("cfg=2");
  describe_frames(source, "", methods, {1}, opt, {}, &st);
  EXPECT_EQ(st.methods[0].computed, 1u);
  EXPECT_EQ(st.methods[1].cached, 1u);
  opt.perturbation.rotate = true;
  res = describe_frames(source, "", methods, {1}, opt, {}, &st);
  EXPECT_EQ(st.methods[0].computed, 1u);
  EXPECT_EQ(st.methods[1].computed, 1u);
  const double yaw = perturbation_yaw(opt.perturbation, 1);
  EXPECT_NEAR(res[0][1].values[0], std::cos(yaw), 1e-5);
  EXPECT_NEAR(res[0][1].values[1], std::sin(yaw), 1e-5);
  EXPECT_TRUE(std::filesystem::exists(dir / ("fake-" + fingerprint("cfg=1")) / "fake" / "none" / "000008.desc"));

  EXPECT_THROW(describe_frames(source, "", methods, {10}, opt), dsc::Error);
}

TEST(Harness, PrefetchLoadsEachFrameOnceForAllPerturbations) {
  const auto dir = dsc::test::temp_dir("prefetch");
  FakeSource source(8);
  auto method = std::make_shared<FakeMethod>();
  std::vector<MethodEntry> methods{{"fake", method, "1"}};
  DescribeOptions opt;
  opt.cache_dir = dir;
  PerturbConfig rot, occ;
  rot.rotate = true;
  occ.occlude = true;
  std::vector<DescribeStats> st;
  prefetch_descriptors(source, "", methods, {0, 2, 4, 6}, {PerturbConfig{}, rot, occ}, opt, {}, &st);
  EXPECT_EQ(source.loads.load(), 4);
  EXPECT_EQ(method->calls.load(), 12);
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[1].methods[0].computed, 4u);
  opt.perturbation = rot;
  DescribeStats s1;
  const auto d = describe_frames(source, "", methods, {0, 2, 4, 6}, opt, {}, &s1);
  EXPECT_EQ(s1.methods[0].cached, 4u);
  EXPECT_EQ(source.loads.load(), 4);
  EXPECT_NEAR(d[0][2].values[0], 2 * std::cos(perturbation_yaw(rot, 2)), 1e-5);
  prefetch_descriptors(source, "", methods, {0, 2, 4, 6, 7}, {rot}, opt, {}, &st);
  EXPECT_EQ(source.loads.load(), 5);  // only frame 7 was missing
  EXPECT_THROW(prefetch_descriptors(source, "", methods, {0}, {rot}, DescribeOptions{}), dsc::Error);
}

TEST(Harness, ScoresPairsWithSimilarity) {
  FakeSource source(6);
  auto method = std::make_shared<FakeMethod>();
  std::vector<MethodEntry> methods{{"fake", method, "0"}};
  const auto desc = describe_frames(source, "", methods, {0, 2, 5}, DescribeOptions{});
  std::vector<Pair> pairs{{5, 0, 0}, {2, 0, 1}, {5, 2, 1}};
  const auto scores = score_pairs(*method, desc[0], desc[0], pairs, 2);
  EXPECT_EQ(scores, (std::vector<double>{-5.0, -2.0, -3.0}));
  pairs.push_back({4, 0, 1});
  EXPECT_THROW(score_pairs(*method, desc[0], desc[0], pairs, 2), dsc::Error);
}

TEST(Harness, ParallelForRethrows) {
  std::atomic<int> n{0};
  parallel_for(100, 2, [&](std::size_t) { ++n; });
  EXPECT_EQ(n.load(), 100);
  EXPECT_THROW(parallel_for(100, 2, [&](std::size_t i) { if (i == 50) throw dsc::Error("x"); }), dsc::Error);
}
