#pragma once
// Runs the `dsc` binary under test (DSC_BINARY) as a user does, for the CLI tests.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace dsc::test {

struct CliRun {
  int code = -1;    // exit status; -1 when the command did not exit normally
  std::string out;  // stdout and stderr together
};

// `env 'DSC_BINARY' args` through the shell; `env` is VAR=value ... (or empty).
inline CliRun run_dsc(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + " '" + DSC_BINARY + "' " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A fresh temporary folder per test, removed afterwards; at(name) is a quoted path inside it.
class CliTempDir : public ::testing::Test {
 protected:
  explicit CliTempDir(std::string tag) : tag_(std::move(tag)) {}
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() / ("dsc-" + tag_ + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_);
  }
  void TearDown() override { std::filesystem::remove_all(root_); }
  std::string at(const std::string& name) const { return "'" + (root_ / name).string() + "'"; }
  std::string tag_;
  std::filesystem::path root_;
};

}  // namespace dsc::test
