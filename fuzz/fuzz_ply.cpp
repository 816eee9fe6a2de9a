// PLY scans (io::parse_ply: ascii, binary little / big endian, any vertex properties, elements
// before the vertices) and their field list (io::ply_fields). Contract: a clean refusal naming
// the buffer, or finite points, no more than the data can hold (a vertex of x y z takes at least
// 3 bytes), and a finite header timestamp.
#include <cmath>
#include <string_view>

#include "dsc/cloud_formats.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  PointCloud c;
  double t = 0.5;
  if (fuzz::accepts("fuzz.ply", [&] { c = io::parse_ply(bytes, "fuzz.ply", &t); })) {
    fuzz::expect_finite_points(c, "parse_ply");
    if (c.size() > size / 3) fuzz::finding("parse_ply returned more points than the data can hold");
    if (!std::isfinite(t)) fuzz::finding("parse_ply returned a non-finite timestamp");
  }
  fuzz::accepts("fuzz.ply", [&] { io::ply_fields(bytes, "fuzz.ply"); });
  return 0;
}
