#pragma once
// Shared pieces of the CLI: sub-command registration and the progress bar.
#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dsc/progress.hpp"

namespace dsc::cli {

// A sub-command adds its options to `sub` and returns the function that runs it (exit code).
using Setup = std::function<std::function<int()>(CLI::App& sub)>;

struct Command {
  std::string name;
  std::string help;
  Setup setup;
};
std::vector<Command>& registry();

struct Registrar {
  Registrar(std::string name, std::string help, Setup setup) {
    registry().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

// A progress bar on stderr (redrawn at most 10 times a second; plain lines when stderr is not
// a terminal). Use as a dsc::ProgressFn.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  void operator()(std::size_t done, std::size_t total, const std::string& status);
  ProgressFn fn();
  void finish();

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_, last_;
  bool tty_ = false;
  bool drawn_ = false;
  int last_percent_ = -1;
};

}  // namespace dsc::cli

#define DSC_CONCAT_(a, b) a##b
#define DSC_CONCAT(a, b) DSC_CONCAT_(a, b)
// DSC_COMMAND("describe", "help text", [](CLI::App& sub) { ...; return [=] { return 0; }; })
#define DSC_COMMAND(name, help, setup) \
  static ::dsc::cli::Registrar DSC_CONCAT(dsc_command_, __LINE__)(name, help, setup)
