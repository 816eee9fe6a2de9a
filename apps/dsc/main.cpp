// dsc: Deep Scan Context command-line tool. Each sub-command lives in cmd_<name>.cpp.
#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"

int main(int argc, char** argv) {
  // glibc returns freed blocks above its trim / mmap thresholds to the kernel, so per-frame
  // buffers of a few MB (the simulator's hits and clouds, torch tensors) are faulted in again on
  // every frame, worst in threads with a fresh arena. Measured on the idle machine, KITTI 00
  // frames 0-999 in new threads with tiles cached: 99.9 -> 167 frames/s on 2 threads, 54 -> 88 on 1
  // (docs/simulator.md, Speed); training 7.7 -> 16.7 tuples/s (docs/training.md). The price: up
  // to 256 MiB of freed memory an arena stays mapped.
  dsc::tune_malloc_for_tensors();
  CLI::App app{"dsc: Deep Scan Context LiDAR place recognition"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dsc 0.1.0");
  std::function<int()> run;
  std::vector<std::function<int()>> runners(dsc::cli::registry().size());
  std::size_t i = 0;
  for (auto& cmd : dsc::cli::registry()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.help);
    runners[i] = cmd.setup(*sub);
    sub->callback([&run, &runners, i] { run = runners[i]; });
    ++i;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    return run ? run() : 0;
  } catch (const dsc::Error& e) {
    std::fprintf(stderr, "dsc: error: %s\n", e.what());
    return e.kind() == dsc::Error::Kind::BadInput ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dsc: internal error: %s\n", e.what());
    return 1;
  }
}
