#include <filesystem>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "test_data.hpp"

namespace fs = std::filesystem;

TEST(AtomicFile, CommitWritesAndNoTemporaryRemains) {
  const auto dir = dsc::test::temp_dir("atomic");
  const auto path = dir / "out.bin";
  dsc::write_file_atomic(path, "hello");
  EXPECT_EQ(dsc::read_file(path), "hello");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);
}

TEST(AtomicFile, WithoutCommitNothingIsLeftAndOldFileSurvives) {
  const auto dir = dsc::test::temp_dir("atomic2");
  const auto path = dir / "out.bin";
  dsc::write_file_atomic(path, "old");
  {
    dsc::AtomicFile f(path);
    f.write("new-partial", 11);
    // no commit: as if an exception unwound the writer
  }
  EXPECT_EQ(dsc::read_file(path), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);
}

TEST(AtomicFile, MissingFileIsAClearError) {
  try {
    dsc::read_file("/nonexistent/dir/file.bin");
    FAIL();
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/file.bin: no such file"), std::string::npos);
  }
}
