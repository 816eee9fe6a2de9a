#pragma once
// Shared pieces of the fuzz harnesses (docs/io.md, fuzzing). Every harness feeds one input to a
// reader and enforces the library's promise about bad input: the only exception that may leave
// a reader is dsc::Error of Kind::BadInput whose message starts with the file's path. Anything
// else (another exception type, an Internal error, a crash, a sanitizer report, a result that
// breaks the reader's contract) aborts, which libFuzzer records as a finding.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "dsc/error.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::fuzz {

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// One scratch file per process (and name), in /dev/shm when it exists: readers take paths. Every
// scratch path is removed when the process exits normally (a finding leaves its input there).
struct ScratchFiles {
  std::vector<std::filesystem::path> paths;
  ~ScratchFiles() {
    std::error_code ec;
    for (const auto& p : paths) std::filesystem::remove(p, ec);
  }
};

inline std::filesystem::path scratch(const std::string& name) {
  static const std::filesystem::path dir =
      std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path();
  static ScratchFiles files;
  const auto path = dir / ("dsc-fuzz-" + std::to_string(::getpid()) + "-" + name);
  if (std::find(files.paths.begin(), files.paths.end(), path) == files.paths.end()) files.paths.push_back(path);
  return path;
}

inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const auto path = scratch(name);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) finding("cannot write the scratch file " + path.string());
  if (size > 0 && std::fwrite(data, 1, size, f) != size) finding("short write to " + path.string());
  std::fclose(f);
  return path;
}

// Runs fn; a dsc::Error of kind BadInput whose message starts with "`source`: " (or with
// `alt_prefix`, where given) is the expected refusal (returns false); normal completion returns
// true; everything else is a finding.
template <class Fn>
bool accepts(const std::string& source, Fn&& fn, const std::string& alt_prefix = {}) {
  try {
    fn();
    return true;
  } catch (const dsc::Error& e) {
    const std::string msg = e.what();
    if (e.kind() != dsc::Error::Kind::BadInput) finding("Internal error for bad input: " + msg);
    if (!source.empty() && msg.rfind(source + ": ", 0) != 0 && (alt_prefix.empty() || msg.rfind(alt_prefix, 0) != 0))
      finding("error does not start with the path: " + msg);
    return false;
  } catch (const std::exception& e) {
    finding(std::string("exception other than dsc::Error: ") + e.what());
  } catch (...) {
    finding("unknown exception");
  }
}

inline void expect_finite_points(const PointCloud& c, const char* reader) {
  for (const auto& p : c.points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      finding(std::string(reader) + " returned a non-finite point");
}

}  // namespace dsc::fuzz
