#pragma once
// PLY scans and the byte-buffer parsers behind dsc_io's scan readers (dsc/io.hpp): each parses
// bytes already in memory and throws dsc::Error naming `name`, so tests and fuzzers call them
// directly. io::read_cloud also takes .ply.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "dsc/point_cloud.hpp"

namespace dsc::io {

// PLY, format ascii / binary_little_endian / binary_big_endian: the vertex element's x y z and
// optional intensity (also scalar_intensity, reflectance, i) of any scalar type (float, double,
// the integer types); other vertex properties and elements before the vertices (faces, with list
// properties) are skipped, bytes after the vertices ignored, NaN points dropped. A header line
// "comment timestamp T" (seconds) sets *time when time is given. An element count beyond the
// data is "truncated PLY: ...".
PointCloud read_ply(const std::filesystem::path& path, double* time = nullptr);
PointCloud parse_ply(std::string_view bytes, const std::string& name, double* time = nullptr);

// The parser behind read_pcd, over the file's bytes.
PointCloud parse_pcd(std::string_view bytes, const std::string& name);

// "x:float32", "intensity:uint8", "normal:float32[3]", ... of a header (the first bytes of a file).
std::vector<std::string> pcd_fields(std::string_view header_bytes, const std::string& name);
std::vector<std::string> ply_fields(std::string_view header_bytes, const std::string& name);

}  // namespace dsc::io
