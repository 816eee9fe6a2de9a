#pragma once
// Where tests find the real data of ../shared/data. Tests that need it call
// DSC_REQUIRE_SHARED_DATA() and are skipped where the folder is absent.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

namespace dsc::test {

inline std::filesystem::path shared_data() {
  if (const char* env = std::getenv("DSC_SHARED_DATA")) return env;
  return DSC_SHARED_DATA;
}
inline bool have_shared_data() { return std::filesystem::exists(shared_data() / "README.md"); }
inline std::filesystem::path source_dir() { return DSC_SOURCE_DIR; }

// A fresh empty folder for one test's files.
inline std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("dsc_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace dsc::test

#define DSC_REQUIRE_SHARED_DATA()                                                   \
  do {                                                                              \
    if (!::dsc::test::have_shared_data()) GTEST_SKIP() << "../shared/data absent"; \
  } while (0)
