#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/database.hpp"
#include "dsc/error.hpp"
#include "test_data.hpp"

namespace fs = std::filesystem;
using dsc::Database;
using dsc::DatabaseConfig;
using dsc::Match;

namespace {

std::vector<float> unit_vector(std::mt19937_64& rng, std::size_t dim) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> v(dim);
  double n = 0;
  for (auto& x : v) {
    x = g(rng);
    n += double(x) * x;
  }
  for (auto& x : v) x = static_cast<float>(x / std::sqrt(n));
  return v;
}

// Points around `centres` cluster centres (noise sigma per dimension), not normalised.
std::vector<std::vector<float>> clustered(std::mt19937_64& rng, std::size_t n, std::size_t dim,
                                          std::size_t centres, float sigma) {
  std::vector<std::vector<float>> c;
  for (std::size_t i = 0; i < centres; ++i) c.push_back(unit_vector(rng, dim));
  std::normal_distribution<float> g(0.0f, sigma);
  std::uniform_int_distribution<std::size_t> pick(0, centres - 1);
  std::vector<std::vector<float>> out;
  for (std::size_t i = 0; i < n; ++i) {
    auto v = c[pick(rng)];
    for (auto& x : v) x += g(rng);
    out.push_back(v);
  }
  return out;
}

void expect_same(const std::vector<Match>& a, const std::vector<Match>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index, b[i].index) << what << " rank " << i;
    EXPECT_EQ(a[i].frame, b[i].frame) << what << " rank " << i;
    EXPECT_EQ(a[i].distance, b[i].distance) << what << " rank " << i;
  }
}

std::vector<DatabaseConfig::Kernel> available_kernels() {
  std::vector<DatabaseConfig::Kernel> ks{DatabaseConfig::Kernel::Portable};
  for (auto k : {DatabaseConfig::Kernel::Avx2, DatabaseConfig::Kernel::Avx512Vnni}) {
    try {
      DatabaseConfig c;
      c.kernel = k;
      Database probe(4, c);
      ks.push_back(k);
    } catch (const dsc::Error&) {
    }
  }
  return ks;
}

// Queries: half of them near stored keys (so the answer is a clear winner), half random.
void check_exact(const Database& db, std::mt19937_64& rng, std::size_t queries, const std::string& what) {
  std::uniform_int_distribution<std::size_t> pick(0, db.size() - 1);
  std::normal_distribution<float> g(0.0f, 0.05f);
  for (std::size_t t = 0; t < queries; ++t) {
    std::vector<float> q;
    if (t % 2 == 0) {
      const float* k = db.key(pick(rng));
      q.assign(k, k + db.dim());
      for (auto& x : q) x += g(rng);
    } else {
      q = unit_vector(rng, db.dim());
    }
    for (std::size_t k : {1u, 10u}) {
      expect_same(db.query(q, k), db.query_brute_force(q.data(), k), what + " k=" + std::to_string(k));
    }
  }
}

}  // namespace

TEST(Crc32, KnownValues) {
  EXPECT_EQ(dsc::crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(dsc::crc32("", 0), 0u);
  // Running value: split input gives the same CRC.
  EXPECT_EQ(dsc::crc32("6789", 4, dsc::crc32("12345", 5)), 0xCBF43926u);
}

TEST(Database, HandMadeNearestAndDistances) {
  Database db(3);
  db.add({0, 0, 0}, 10, 0.0);
  db.add({3, 4, 0}, 11, 1.0);
  db.add({1, 0, 0}, 12, 2.0);
  const auto r = db.query({0.9f, 0.0f, 0.0f}, 3);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].frame, 12);
  EXPECT_NEAR(r[0].distance, 0.1, 1e-6);
  EXPECT_EQ(r[1].frame, 10);
  EXPECT_NEAR(r[1].distance, 0.9, 1e-6);
  EXPECT_EQ(r[2].frame, 11);
  EXPECT_NEAR(r[2].distance, std::sqrt(2.1 * 2.1 + 16.0), 1e-6);
  EXPECT_EQ(db.query({0.9f, 0.0f, 0.0f}, 10).size(), 3u);  // k > size
  EXPECT_TRUE(db.query({0.9f, 0.0f, 0.0f}, 0).empty());
  EXPECT_THROW(db.add({1, 2}, 1, 0.0), dsc::Error);           // wrong dimension
  EXPECT_THROW(db.query({1, 2}, 1), dsc::Error);
  EXPECT_THROW(db.add({NAN, 0, 0}, 1, 0.0), dsc::Error);      // non-finite key
  EXPECT_THROW(db.query({0, INFINITY, 0}, 1), dsc::Error);
  EXPECT_THROW(db.query({0, 0, 0}, 1, INFINITY, INFINITY), dsc::Error);
  EXPECT_TRUE(Database(3).query({0, 0, 0}, 5).empty());       // empty database
}

TEST(Database, ExclusionWindowHonoured) {
  // Key of frame i is (i, 0, 0, 0); frame i is stored at time i seconds.
  Database db(4, DatabaseConfig{32});
  for (int i = 0; i < 100; ++i) db.add({float(i), 0, 0, 0}, 1000 + i, double(i));
  // Query the key of frame 90 at t = 100 with T = 30: only frames with time <= 70 qualify.
  auto r = db.query({90, 0, 0, 0}, 3, 100.0, 30.0);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].frame, 1070);  // the boundary t_query - T itself is a candidate
  EXPECT_DOUBLE_EQ(r[0].distance, 20.0);
  EXPECT_EQ(r[1].frame, 1069);
  EXPECT_EQ(r[2].frame, 1068);
  // Nothing old enough: empty answer.
  EXPECT_TRUE(db.query({5, 0, 0, 0}, 1, 20.0, 30.0).empty());
  // Window covering everything but frame 0.
  r = db.query({50, 0, 0, 0}, 200, 30.0, 30.0);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].frame, 1000);
}

TEST(Database, ExclusionWithUnsortedTimes) {
  std::mt19937_64 rng(7);
  Database db(16, DatabaseConfig{64});
  std::uniform_real_distribution<double> t(0.0, 100.0);
  for (int i = 0; i < 500; ++i) db.add(unit_vector(rng, 16), i, t(rng));
  for (int j = 0; j < 50; ++j) {
    const auto q = unit_vector(rng, 16);
    const double tq = t(rng);
    const auto r = db.query(q, 5, tq, 30.0);
    for (const auto& m : r) {
      EXPECT_LE(db.time(m.index), tq - 30.0);
    }
    expect_same(r, db.query_brute_force(q.data(), 5, tq, 30.0), "unsorted times");
  }
}

TEST(Database, ExactEqualsBruteForceRandomEveryKernel) {
  for (auto kernel : available_kernels()) {
    std::mt19937_64 rng(42);
    DatabaseConfig cfg;
    cfg.chunk_rows = 512;
    cfg.kernel = kernel;
    Database db(256, cfg);
    // Incremental: query after each batch of adds (sizes not multiples of 16 included).
    for (std::size_t batch : {1u, 15u, 17u, 500u, 1000u, 467u}) {
      for (std::size_t i = 0; i < batch; ++i) db.add(unit_vector(rng, 256), std::int64_t(db.size()), 0.0);
      check_exact(db, rng, 20, db.kernel_name() + " n=" + std::to_string(db.size()));
    }
  }
}

TEST(Database, ExactEqualsBruteForceClusteredAndDuplicates) {
  std::mt19937_64 rng(3);
  Database db(256, DatabaseConfig{256});
  const auto pts = clustered(rng, 1500, 256, 20, 0.02f);
  for (std::size_t i = 0; i < pts.size(); ++i) db.add(pts[i], std::int64_t(i), double(i));
  for (std::size_t i = 0; i < 20; ++i) db.add(pts[i], std::int64_t(5000 + i), 2000.0);  // exact duplicates: ties
  check_exact(db, rng, 60, "clustered");
  // A stored key finds itself and its duplicate, ties broken by insertion order.
  const auto r = db.query(pts[3], 2);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].frame, 3);
  EXPECT_EQ(r[1].frame, 5003);
  EXPECT_EQ(r[0].distance, 0.0);
  EXPECT_EQ(r[1].distance, 0.0);
}

TEST(Database, OddDimensionsAndScales) {
  std::mt19937_64 rng(5);
  for (std::size_t dim : {1u, 7u, 20u, 33u}) {
    Database db(dim, DatabaseConfig{64});
    std::uniform_real_distribution<float> s(0.01f, 100.0f);
    for (int i = 0; i < 300; ++i) {
      auto v = unit_vector(rng, dim);
      const float scale = s(rng);
      for (auto& x : v) x *= scale;
      db.add(v, i, 0.0);
    }
    db.add(std::vector<float>(dim, 0.0f), 999, 0.0);  // the zero vector
    check_exact(db, rng, 20, "dim " + std::to_string(dim));
  }
}

TEST(Database, PrunesOnRandomData) {
  // Behaviour, not timing: the bound pass must leave only a handful of exact distances.
  std::mt19937_64 rng(11);
  Database db(256);
  for (int i = 0; i < 4000; ++i) db.add(unit_vector(rng, 256), i, 0.0);
  std::size_t refined = 0;
  for (int j = 0; j < 20; ++j) {
    db.query(unit_vector(rng, 256), 1);
    refined += Database::query_stats().refined;
    EXPECT_EQ(Database::query_stats().scanned, 4000u);
  }
  EXPECT_LT(refined, 20u * 100u);
}

TEST(Database, RerankAndRetrieve) {
  Database db(2);
  for (int i = 0; i < 10; ++i) db.add({float(i), 0}, i, 0.0);
  // Similarity prefers frame 7 whatever the key distance says.
  auto sim = [](dsc::FrameId f) { return f == 7 ? 1.0 : -double(f); };
  dsc::RetrievalTraits traits;
  traits.key_is_final = false;
  traits.candidates = 10;
  auto r = dsc::retrieve(db, {0, 0}, 2, traits, sim);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].frame, 7);
  EXPECT_EQ(r[1].frame, 0);
  traits.candidates = 3;  // 7 is not among the 3 nearest keys
  r = dsc::retrieve(db, {0, 0}, 1, traits, sim);
  EXPECT_EQ(r[0].frame, 0);
  traits.key_is_final = true;
  r = dsc::retrieve(db, {6.8f, 0}, 1, traits, sim);
  EXPECT_EQ(r[0].frame, 7);
  EXPECT_NEAR(r[0].score, -0.2, 1e-6);
}

// A fresh file each time: re-truncating one file costs a flush (~5 ms) on ext4.
void write_plain(const fs::path& path, const std::string& bytes) {
  fs::remove(path);
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// ---- Persistence ----------------------------------------------------------------------------

namespace {
Database small_db(std::mt19937_64& rng, int n = 40) {
  Database db(8, DatabaseConfig{16});
  db.set_origin({"dsc", "model 0123456789abcdef"});  // saved too: truncations and flips cut it
  for (int i = 0; i < n; ++i) {
    std::optional<Eigen::Matrix4d> pose;
    if (i % 3 == 0) {
      pose = Eigen::Matrix4d::Identity();
      (*pose)(0, 3) = i * 1.5;
      (*pose)(1, 2) = -0.25 * i;
    }
    std::vector<float> payload(i % 4, float(i));
    db.add(unit_vector(rng, 8), 100 + i, 0.1 * i, pose, payload);
  }
  return db;
}
}  // namespace

TEST(DatabaseFile, SaveLoadRoundTrip) {
  std::mt19937_64 rng(9);
  const Database db = small_db(rng);
  const auto path = dsc::test::temp_dir("dbfile") / "map.dscdb";
  db.save(path);
  const Database back = Database::load(path);
  ASSERT_EQ(back.size(), db.size());
  ASSERT_EQ(back.dim(), db.dim());
  EXPECT_EQ(back.origin().method, "dsc");
  EXPECT_EQ(back.origin().made_from, "model 0123456789abcdef");
  for (std::size_t i = 0; i < db.size(); ++i) {
    const auto a = db.entry(i), b = back.entry(i);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.time, b.time);
    ASSERT_EQ(a.pose.has_value(), b.pose.has_value());
    if (a.pose) {
      EXPECT_EQ(*a.pose, *b.pose);
    }
    EXPECT_EQ(db.payload(i), back.payload(i));
    EXPECT_EQ(std::vector<float>(db.key(i), db.key(i) + 8), std::vector<float>(back.key(i), back.key(i) + 8));
  }
  for (int j = 0; j < 30; ++j) {
    const auto q = unit_vector(rng, 8);
    expect_same(db.query(q, 5, 3.0, 1.0), back.query(q, 5, 3.0, 1.0), "reloaded");
  }
  // Saving over an existing file replaces it whole and leaves no temporary behind.
  back.save(path);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator{}), 1);
  EXPECT_EQ(Database::load(path).size(), 40u);
}

TEST(DatabaseFile, EveryTruncationRefused) {
  std::mt19937_64 rng(10);
  const auto dir = dsc::test::temp_dir("dbtrunc");
  const auto path = dir / "map.dscdb";
  small_db(rng, 12).save(path);  // poses, payloads and their absence: every field is cut
  const std::string bytes = dsc::read_file(path);
  const auto cut = dir / "cut.dscdb";
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    write_plain(cut, bytes.substr(0, len));
    try {
      Database::load(cut);
      ADD_FAILURE() << "accepted a file cut at " << len << " of " << bytes.size() << " bytes";
    } catch (const dsc::Error& e) {
      EXPECT_NE(std::string(e.what()).find(cut.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(Database::load(dir / "missing.dscdb"), dsc::Error);
}

TEST(DatabaseFile, EveryFlippedByteRefused) {
  std::mt19937_64 rng(12);
  const auto dir = dsc::test::temp_dir("dbflip");
  const auto path = dir / "map.dscdb";
  small_db(rng, 12).save(path);
  const std::string bytes = dsc::read_file(path);
  const auto bad = dir / "bad.dscdb";
  for (std::size_t pos = 0; pos < bytes.size(); ++pos) {
    std::string b = bytes;
    b[pos] = static_cast<char>(b[pos] ^ 0x10);
    write_plain(bad, b);
    try {
      Database::load(bad);
      ADD_FAILURE() << "accepted a flipped byte at " << pos;
    } catch (const dsc::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(bad.string()), std::string::npos) << msg;
      // Outside the magic, version and size fields, it is the checksum that catches it.
      if ((pos >= 12 && pos < 24) || pos >= 32) {
        EXPECT_NE(msg.find("checksum"), std::string::npos) << pos << ": " << msg;
      }
    }
  }
  // A text file is not a database.
  dsc::write_file_atomic(bad, "hello, world, this is not a database at all\n");
  EXPECT_THROW(Database::load(bad), dsc::Error);
}

// ---- Concurrency ------------------------------------------------------------------------------

TEST(Database, ConcurrentReadersSeeAPrefix) {
  constexpr std::size_t kDim = 32, kAdds = 3000, kReaders = 3;
  std::mt19937_64 rng(21);
  std::vector<std::vector<float>> keys;
  for (std::size_t i = 0; i < kAdds; ++i) keys.push_back(unit_vector(rng, kDim));
  Database db(kDim, DatabaseConfig{64});  // many chunks: the directory grows under the readers
  struct Seen {
    std::vector<float> q;
    std::size_t before, after;
    std::vector<Match> answer;
  };
  // Gates, so that the test does not depend on the scheduler (under load the writer can finish
  // before a reader runs once): the writer starts only after every reader has answered one
  // query, and at half its adds it waits until every reader has kept one answer taken while the
  // database held at least half (and so was still growing, or just full).
  constexpr std::size_t kHalf = kAdds / 2;
  std::atomic<bool> done{false};
  std::atomic<std::size_t> started{0}, mid{0};
  std::vector<std::vector<Seen>> seen(kReaders);
  std::vector<std::thread> readers;
  for (std::size_t t = 0; t < kReaders; ++t) {
    readers.emplace_back([&, t] {
      std::mt19937_64 r(100 + t);
      bool first = true, kept_mid = false;
      while (!done.load()) {
        Seen s;
        s.q = unit_vector(r, kDim);
        s.before = db.size();
        s.answer = db.query(s.q, 3);
        s.after = db.size();
        const bool is_mid = !kept_mid && s.before >= kHalf;
        if (seen[t].size() < 400 || is_mid) seen[t].push_back(std::move(s));
        if (first) started.fetch_add(1);
        if (is_mid) mid.fetch_add(1);
        first = false;
        kept_mid = kept_mid || is_mid;
        std::this_thread::yield();
      }
    });
  }
  while (started.load() < kReaders) std::this_thread::yield();
  for (std::size_t i = 0; i < kAdds; ++i) {
    if (i == kHalf) {
      while (mid.load() < kReaders) std::this_thread::yield();
    }
    db.add(keys[i], std::int64_t(i), double(i));
    if (i % 64 == 0) std::this_thread::yield();
  }
  done = true;
  for (auto& th : readers) th.join();
  // Each answer is the exact top-3 over some prefix [0, p) with before <= p <= after.
  std::size_t checked = 0;
  for (const auto& v : seen) {
    for (const auto& s : v) {
      bool ok = false;
      for (std::size_t p = s.before; p <= s.after && !ok; ++p) {
        std::vector<std::pair<double, std::size_t>> all;
        for (std::size_t i = 0; i < p; ++i) all.push_back({dsc::l2_squared(s.q.data(), keys[i].data(), kDim), i});
        std::sort(all.begin(), all.end());
        all.resize(std::min<std::size_t>(3, all.size()));
        ok = all.size() == s.answer.size();
        for (std::size_t j = 0; ok && j < all.size(); ++j) ok = all[j].second == s.answer[j].index;
      }
      EXPECT_TRUE(ok) << "answer matches no prefix in [" << s.before << ", " << s.after << "]";
      ++checked;
    }
  }
  EXPECT_GE(checked, 2 * kReaders);  // at least the first answer and the mid answer of each reader
  expect_same(db.query(keys[5], 3), db.query_brute_force(keys[5].data(), 3), "after the writer");
}

// ---- Approximate (FAISS IVF-Flat) ------------------------------------------------------------

TEST(ApproximateIndex, AllCellsProbedIsExactAndWindowHonoured) {
#ifndef DSC_TEST_FAISS
  GTEST_SKIP() << "dsc::ApproximateIndex needs FAISS (DSC_WITH_FAISS)";
#endif
  std::mt19937_64 rng(31);
  Database db(32);
  const auto pts = clustered(rng, 2000, 32, 10, 0.05f);
  for (std::size_t i = 0; i < 1500; ++i) db.add(pts[i], std::int64_t(i), double(i));
  dsc::ApproximateConfig cfg;
  cfg.nlist = 8;
  cfg.nprobe = 8;  // every cell: exact
  dsc::ApproximateIndex ann(db, cfg);
  for (std::size_t i = 1500; i < 2000; ++i) db.add(pts[i], std::int64_t(i), double(i));
  ann.sync();
  EXPECT_EQ(ann.size(), 2000u);
  for (int j = 0; j < 30; ++j) {
    const auto q = unit_vector(rng, 32);
    expect_same(ann.query(q.data(), 5), db.query(q, 5), "ivf full probe");
    const auto r = ann.query(q.data(), 5, 1000.0, 30.0);
    for (const auto& m : r) {
      EXPECT_LE(db.time(m.index), 970.0);
    }
    expect_same(r, db.query(q, 5, 1000.0, 30.0), "ivf windowed");
  }
}

namespace {

// A database file built by hand: header, the given entry bytes, a valid CRC.
std::string crafted_db(std::uint32_t dim, std::uint64_t count, const std::string& entries) {
  std::string f("DSCDB\r\n\x1a", 8);
  auto put = [&f](const auto& v) { f.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(std::uint32_t{1});
  put(dim);
  put(count);
  put(std::uint64_t{32 + entries.size() + 4});
  f += entries;
  put(dsc::crc32(f.data(), f.size()));
  return f;
}

std::string crafted_entry(std::int64_t frame, double time, const std::vector<float>& key, const std::vector<float>& payload) {
  std::string e;
  auto put = [&e](const auto& v) { e.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(frame);
  put(time);
  put(std::uint8_t{0});
  put(static_cast<std::uint32_t>(payload.size()));
  for (float v : key) put(v);
  for (float v : payload) put(v);
  return e;
}

void expect_refused(const std::string& bytes, const std::string& what) {
  const auto path = dsc::test::temp_dir("dbcraft") / "crafted.dscdb";
  dsc::write_file_atomic(path, bytes);
  try {
    Database::load(path);
    ADD_FAILURE() << "accepted: " << what;
  } catch (const dsc::Error& e) {
    EXPECT_EQ(e.kind(), dsc::Error::Kind::BadInput);
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

}  // namespace

// Sizes are checked against the bytes present before anything is allocated: a 36-byte file that
// claims 2^28-d keys used to allocate 1 GiB, and 2^32-1 threw bad_alloc.
TEST(DatabaseFile, ImpossibleSizesRefusedBeforeAllocation) {
  expect_refused(crafted_db(1u << 28, 0, ""), "exceeds the format's limit");
  expect_refused(crafted_db(0xFFFFFFFFu, 0, ""), "exceeds the format's limit");
  expect_refused(crafted_db(8, std::uint64_t{1} << 60, ""), "entries of dimension 8");
  expect_refused(crafted_db(2, 2, crafted_entry(0, 0.0, {1.f, 0.f}, {})), "entries of dimension 2");
}

// Ids and times no map can hold: INT64_MAX made `loop --load-db` wrap the next frame's id, a
// time of DBL_MAX disabled the exclusion window.
TEST(DatabaseFile, ImpossibleIdsTimesAndPosesRefused) {
  expect_refused(crafted_db(2, 1, crafted_entry(INT64_MAX, 0.0, {1.f, 0.f}, {})), "frame id");
  expect_refused(crafted_db(2, 1, crafted_entry(-1, 0.0, {1.f, 0.f}, {})), "frame id");
  expect_refused(crafted_db(2, 1, crafted_entry(3, 1.7976931348623157e308, {1.f, 0.f}, {})), "not a timestamp");
  expect_refused(crafted_db(2, 1, crafted_entry(3, std::nan(""), {1.f, 0.f}, {})), "not a timestamp");
  expect_refused(crafted_db(2, 1, crafted_entry(3, 0.5, {std::nanf(""), 0.f}, {})), "non-finite");
  // The largest id and time the format takes load.
  const auto path = dsc::test::temp_dir("dbcraft_ok") / "ok.dscdb";
  dsc::write_file_atomic(path, crafted_db(2, 2,
                                          crafted_entry(std::int64_t{1} << 62, 1e11, {1.f, 0.f}, {}) +
                                              crafted_entry(7, -1e11, {0.f, 1.f}, {2.f})));
  const Database db = Database::load(path);
  ASSERT_EQ(db.size(), 2u);
  EXPECT_EQ(db.frame(0), std::int64_t{1} << 62);
  EXPECT_EQ(db.time(1), -1e11);
  EXPECT_TRUE(db.payload(0).empty());
  EXPECT_EQ(db.payload(1), std::vector<float>{2.f});
}

// ---- Origin: which method and model made a map ------------------------------------------------

// The origin given to save() is the one loaded; a map continued by another method or model is
// refused naming the file and both, the same one accepted.
TEST(DatabaseFile, OriginSavedLoadedAndChecked) {
  const auto dir = dsc::test::temp_dir("dborigin");
  Database db(2);
  db.add(std::vector<float>{1.f, 0.f}, 0, 0.0);
  const dsc::MapOrigin made{"dsc", "model 00000000000000aa"};
  db.save(dir / "map.dscdb", made);
  EXPECT_FALSE(db.origin().known());  // save(path, origin) does not change the database's own
  const Database back = Database::load(dir / "map.dscdb");
  EXPECT_EQ(back.origin(), made);
  const std::string path = (dir / "map.dscdb").string();
  EXPECT_EQ(dsc::check_map_origin(back.origin(), made, path), "");
  for (const dsc::MapOrigin& other : {dsc::MapOrigin{"dsc", "model 00000000000000bb"},
                                      dsc::MapOrigin{"dsc-yaw8", "model 00000000000000aa"},
                                      dsc::MapOrigin{"dsc", "random-init 7"},
                                      dsc::MapOrigin{"pointnetvlad", "model 00000000000000aa"}}) {
    try {
      dsc::check_map_origin(back.origin(), other, path);
      ADD_FAILURE() << "accepted a map of " << made.text() << " for " << other.text();
    } catch (const dsc::Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.kind(), dsc::Error::Kind::BadInput);
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
      EXPECT_NE(msg.find("made by method dsc, model 00000000000000aa"), std::string::npos) << msg;
      EXPECT_NE(msg.find("describes with " + other.text()), std::string::npos) << msg;
    }
  }
  EXPECT_EQ(dsc::MapOrigin({"dsc", "random-init 7"}).text(), "method dsc (random-init 7)");
  EXPECT_EQ(dsc::MapOrigin({"sc", "default"}).text(), "method sc (default)");
  // Re-saved, a loaded map keeps its origin.
  back.save(dir / "again.dscdb");
  EXPECT_EQ(Database::load(dir / "again.dscdb").origin(), made);
}

// A map of format version 1 (no origin) loads with an unknown origin: accepted with a warning
// naming the file.
TEST(DatabaseFile, VersionOneMapHasUnknownOrigin) {
  const auto path = dsc::test::temp_dir("dborigin_v1") / "old.dscdb";
  dsc::write_file_atomic(path, crafted_db(2, 1, crafted_entry(5, 1.0, {1.f, 0.f}, {})));
  const Database db = Database::load(path);
  ASSERT_EQ(db.size(), 1u);
  EXPECT_EQ(db.frame(0), 5);
  EXPECT_FALSE(db.origin().known());
  EXPECT_EQ(db.origin().text(), "unknown");
  const std::string w = dsc::check_map_origin(db.origin(), {"sc", "default"}, path.string());
  EXPECT_EQ(w.rfind(path.string() + ": the map records no method", 0), 0u) << w;
  EXPECT_NE(w.find("method sc (default)"), std::string::npos) << w;
}

// Origin fields the format cannot hold are refused at save (nothing written) and at load.
TEST(DatabaseFile, BadOriginFieldsRefused) {
  const auto dir = dsc::test::temp_dir("dborigin_bad");
  Database db(2);
  db.add(std::vector<float>{1.f, 0.f}, 0, 0.0);
  EXPECT_THROW(db.save(dir / "a.dscdb", {"dsc\n", "default"}), dsc::Error);
  EXPECT_THROW(db.save(dir / "b.dscdb", {"dsc", std::string(1025, 'x')}), dsc::Error);
  EXPECT_FALSE(fs::exists(dir / "a.dscdb"));
  EXPECT_FALSE(fs::exists(dir / "b.dscdb"));
  db.save(dir / "c.dscdb", {"dsc", std::string(1024, 'x')});
  EXPECT_EQ(Database::load(dir / "c.dscdb").origin().made_from.size(), 1024u);
  // Version 2 with a crafted origin: a control byte, a length past the limit.
  auto v2 = [](const std::string& origin) {
    std::string f("DSCDB\r\n\x1a", 8);
    auto put = [&f](const auto& v) { f.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(std::uint32_t{2});
    put(std::uint32_t{2});
    put(std::uint64_t{0});
    put(std::uint64_t{32 + origin.size() + 4});
    f += origin;
    put(dsc::crc32(f.data(), f.size()));
    return f;
  };
  auto field = [](const std::string& s, std::uint16_t n) { return std::string(reinterpret_cast<const char*>(&n), 2) + s; };
  expect_refused(v2(field("ds\x01", 3) + field("default", 7)), "origin method is not printable text");
  expect_refused(v2(field("dsc", 3) + field("", 2000)), "origin made_from of 2000 bytes");
  expect_refused(v2(field("dsc", 3)), "origin made_from runs past the end");
  const auto ok = dir / "v2.dscdb";
  dsc::write_file_atomic(ok, v2(field("sc", 2) + field("default", 7)));
  EXPECT_EQ(Database::load(ok).origin(), dsc::MapOrigin({"sc", "default"}));
}
