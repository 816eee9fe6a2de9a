#pragma once
// Runs the `dsc` binary under test (DSC_BINARY) as a user does, for the CLI tests.
#include <sys/wait.h>

#include <array>
#include <cstdio>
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

}  // namespace dsc::test
