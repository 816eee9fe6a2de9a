// Plain float32 scans (nuScenes, Ouster), NCLT scans, SemanticKITTI labels, read_cloud.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <string>

#include "dsc/cloud_formats.hpp"
#include "dsc/io.hpp"
#include "file_buffer.hpp"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the binary readers assume a little-endian host");

namespace dsc::io {

namespace {

// NCLT velodyne_sync record: uint16 x, y, z; uint8 intensity; uint8 laser id.
constexpr std::size_t kNcltRecord = 8;
constexpr float kNcltScale = 0.005f;    // metres per unit
constexpr float kNcltOffset = -100.0f;  // metres

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

PointCloud read_float_bin(const fs::path& path, int fields) {
  if (fields < 3) {
    throw file_error(path.string(), "a float32 scan needs at least 3 fields a point (x y z), asked for " +
                                        std::to_string(fields));
  }
  if (fields == 4) return read_kitti_bin(path);
  detail::InputFile f(path);
  const auto n_fields = static_cast<std::size_t>(fields);
  const std::size_t n = f.record_count(n_fields * sizeof(float));
  std::vector<float> raw(n * n_fields);
  f.read(raw.data(), raw.size() * sizeof(float));
  PointCloud cloud;
  cloud.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* r = raw.data() + i * n_fields;
    cloud.points[i] = {r[0], r[1], r[2], fields >= 4 ? r[3] : 0.f};
  }
  detail::drop_non_finite(cloud.points);
  return cloud;
}

PointCloud read_nclt_bin(const fs::path& path) {
  detail::InputFile f(path);
  const std::size_t n = f.record_count(kNcltRecord);
  std::vector<unsigned char> raw(n * kNcltRecord);
  f.read(raw.data(), raw.size());
  PointCloud cloud;
  cloud.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* r = raw.data() + i * kNcltRecord;
    std::uint16_t xyz[3];
    std::memcpy(xyz, r, sizeof xyz);
    cloud.points[i] = {static_cast<float>(xyz[0]) * kNcltScale + kNcltOffset,
                       static_cast<float>(xyz[1]) * kNcltScale + kNcltOffset,
                       static_cast<float>(xyz[2]) * kNcltScale + kNcltOffset, static_cast<float>(r[6])};
  }
  return cloud;  // integer coordinates: always finite
}

std::vector<std::uint32_t> read_labels(const fs::path& path) {
  detail::InputFile f(path);
  std::vector<std::uint32_t> labels(f.record_count(sizeof(std::uint32_t)));
  f.read(labels.data(), labels.size() * sizeof(std::uint32_t));
  return labels;
}

PointCloud read_cloud(const fs::path& path) {
  const std::string name = lower(path.filename().string());
  if (ends_with(name, ".pcd")) return read_pcd(path);
  if (ends_with(name, ".ply")) return read_ply(path);
  if (ends_with(name, ".pcd.bin")) return read_float_bin(path, 5);  // nuScenes sweep: x y z intensity ring
  if (ends_with(name, ".bin")) return read_kitti_bin(path);
  throw file_error(path.string(), "unknown point cloud extension (known: .bin = KITTI float32 x y z intensity, "
                                  ".pcd, .ply, .pcd.bin = nuScenes float32 x y z intensity ring; NCLT and other layouts "
                                  "need their explicit reader)");
}

}  // namespace dsc::io
