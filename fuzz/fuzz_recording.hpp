#pragma once
// The whole-file path of the recording harnesses (bags, .db3, MCAP): the input written to a
// scratch file, opened by sources::open_input and every frame read (at most 64). Contract: every
// refusal, at opening or of a frame, is a bad-input dsc::Error naming the file; a source that
// opens has one time per frame, finite and in order, and frames of finite points.
#include <algorithm>
#include <cmath>
#include <string>

#include "dsc/sources.hpp"
#include "fuzz_util.hpp"

namespace dsc::fuzz {

inline void read_recording(const std::uint8_t* data, std::size_t size, const std::string& file, const char* format) {
  const auto path = write_input(file, data, size);
  for (const char* side : {"-journal", "-wal", "-shm"}) scratch(file + side);  // sqlite's, removed at exit
  const std::string p = path.string();
  sources::InputOptions options;
  options.format = format;
  sources::OpenedSource in;
  // Frame errors name the file and the message: "FILE (message 3): ...".
  if (!accepts(p, [&] { in = sources::open_input(path, options); }, p + " (message ")) return;
  const auto& times = in.source->trajectory().times;
  if (times.size() != in.source->size()) finding(std::string(format) + ": not one time per frame");
  for (std::size_t i = 0; i < times.size(); ++i)
    if (!std::isfinite(times[i]) || (i > 0 && times[i] < times[i - 1])) finding(std::string(format) + ": times not finite and in order");
  for (std::size_t i = 0; i < std::min<std::size_t>(in.source->size(), 64); ++i) {
    PointCloud c;
    if (accepts(p, [&] { c = in.source->frame(i); }, p + " (message ")) expect_finite_points(c, format);
  }
}

}  // namespace dsc::fuzz
