// `dsc version`: what this build holds (methods, threads), useful in bug reports.
#include <cstdio>
#include <thread>

#include "cli.hpp"

DSC_COMMAND("version", "Print the version and build information", [](CLI::App&) {
  return [] {
    std::printf("dsc 0.1.0\nhardware threads: %u\n", std::thread::hardware_concurrency());
    return 0;
  };
});
