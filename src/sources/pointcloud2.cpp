// sensor_msgs/PointCloud2: the ROS 1 and ROS 2 (CDR) serialisations, and its points.
#include <algorithm>
#include <cstring>
#include <string>

#include "dsc/byte_order.hpp"
#include "dsc/error.hpp"
#include "dsc/sources/parse.hpp"
#include "message_reader.hpp"

namespace dsc::sources {

namespace {

using Reader = detail::MessageReader;

PointCloud2 decode(Reader& r, bool cdr, const std::string& name) {
  PointCloud2 m;
  if (!cdr) r.get<std::uint32_t>("header.seq");
  m.stamp_sec = cdr ? std::int64_t{r.get<std::int32_t>("header.stamp.sec")}
                   : std::int64_t{r.get<std::uint32_t>("header.stamp.sec")};
  m.stamp_nanosec = r.get<std::uint32_t>("header.stamp.nanosec");
  m.stamp = static_cast<double>(m.stamp_sec) + 1e-9 * m.stamp_nanosec;
  m.frame_id = r.string("header.frame_id");
  m.height = r.get<std::uint32_t>("height");
  m.width = r.get<std::uint32_t>("width");
  const auto nfields = r.get<std::uint32_t>("fields");
  if (nfields > 4096) throw file_error(name, "PointCloud2 with " + std::to_string(nfields) + " fields: corrupt message");
  for (std::uint32_t k = 0; k < nfields; ++k) {
    PointField f;
    f.name = r.string("field name");
    f.offset = r.get<std::uint32_t>("field offset");
    f.datatype = r.get<std::uint8_t>("field datatype");
    f.count = r.get<std::uint32_t>("field count");
    m.fields.push_back(std::move(f));
  }
  m.is_bigendian = r.get<std::uint8_t>("is_bigendian") != 0;
  m.point_step = r.get<std::uint32_t>("point_step");
  m.row_step = r.get<std::uint32_t>("row_step");
  const auto n = r.get<std::uint32_t>("data length");
  m.data = r.bytes(n, "data");
  m.is_dense = r.get<std::uint8_t>("is_dense") != 0;
  return m;
}

int type_size(std::uint8_t t) {
  switch (t) {
    case 1: case 2: return 1;
    case 3: case 4: return 2;
    case 5: case 6: case 7: return 4;
    case 8: return 8;
    default: return 0;
  }
}

const char* type_name(std::uint8_t t) {
  static const char* names[] = {"?", "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  return t <= 8 ? names[t] : "?";
}

template <typename T>
double load(const unsigned char* p, bool swap) {
  return static_cast<double>(load_bytes<T>(p, swap));
}

double load_field(const unsigned char* p, std::uint8_t type, bool swap) {
  switch (type) {
    case 1: return load<std::int8_t>(p, swap);
    case 2: return load<std::uint8_t>(p, swap);
    case 3: return load<std::int16_t>(p, swap);
    case 4: return load<std::uint16_t>(p, swap);
    case 5: return load<std::int32_t>(p, swap);
    case 6: return load<std::uint32_t>(p, swap);
    case 7: return load<float>(p, swap);
    default: return load<double>(p, swap);
  }
}

const PointField* find(const PointCloud2& m, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (const auto& f : m.fields)
      if (f.name == n) return &f;
  return nullptr;
}

}  // namespace

PointCloud2 decode_ros1_pointcloud2(std::string_view bytes, const std::string& name) {
  Reader r = detail::ros1_reader(bytes, name, "PointCloud2");
  return decode(r, false, name);
}

PointCloud2 decode_cdr_pointcloud2(std::string_view bytes, const std::string& name) {
  Reader r = detail::cdr_reader(bytes, name, "PointCloud2");
  return decode(r, true, name);
}

PointCloud pointcloud2_points(const PointCloud2& m, const std::string& name) {
  const PointField* fx = find(m, {"x"});
  const PointField* fy = find(m, {"y"});
  const PointField* fz = find(m, {"z"});
  if (!fx || !fy || !fz) {
    std::string have;
    for (const auto& f : m.fields) have += (have.empty() ? "" : " ") + f.name;
    throw file_error(name, std::string("PointCloud2 has no ") + (!fx ? "x" : !fy ? "y" : "z") + " field (fields: " +
                               (have.empty() ? "none" : have) + ")");
  }
  const PointField* fi = find(m, {"intensity", "i", "reflectivity"});
  const PointField* want[4] = {fx, fy, fz, fi};
  for (int k = 0; k < 4; ++k) {
    const PointField* f = want[k];
    if (!f) continue;
    const int size = type_size(f->datatype);
    if (size == 0) throw file_error(name, "PointCloud2 field '" + f->name + "' has unknown datatype " + std::to_string(f->datatype));
    if (k < 3 && f->datatype != 7 && f->datatype != 8)
      throw file_error(name, "PointCloud2 field '" + f->name + "' is " + type_name(f->datatype) + ", not float32 or float64");
    if (std::uint64_t{f->offset} + static_cast<std::uint64_t>(size) > m.point_step)
      throw file_error(name, "PointCloud2 field '" + f->name + "' at offset " + std::to_string(f->offset) +
                                 " lies beyond point_step " + std::to_string(m.point_step));
  }
  PointCloud cloud;
  const std::uint64_t n = std::uint64_t{m.height} * m.width;
  if (n == 0) return cloud;
  const std::uint64_t need = (std::uint64_t{m.height} - 1) * m.row_step + std::uint64_t{m.width} * m.point_step;
  if (std::uint64_t{m.width} * m.point_step > m.row_step && m.height > 1)
    throw file_error(name, "PointCloud2 row_step " + std::to_string(m.row_step) + " is less than width x point_step");
  if (need > m.data.size())
    throw file_error(name, "PointCloud2 of " + std::to_string(m.height) + " x " + std::to_string(m.width) + " points of " +
                               std::to_string(m.point_step) + " bytes needs " + std::to_string(need) +
                               " bytes of data, the message has " + std::to_string(m.data.size()));
  const bool swap = m.is_bigendian;  // the host is little-endian (static_assert in dsc_io)
  const auto* data = reinterpret_cast<const unsigned char*>(m.data.data());
  cloud.points.reserve(static_cast<std::size_t>(n));
  for (std::uint32_t r = 0; r < m.height; ++r) {
    const unsigned char* row = data + std::uint64_t{r} * m.row_step;
    for (std::uint32_t c = 0; c < m.width; ++c) {
      const unsigned char* p = row + std::uint64_t{c} * m.point_step;
      Point q;
      q.x = static_cast<float>(load_field(p + fx->offset, fx->datatype, swap));
      q.y = static_cast<float>(load_field(p + fy->offset, fy->datatype, swap));
      q.z = static_cast<float>(load_field(p + fz->offset, fz->datatype, swap));
      q.intensity = fi ? static_cast<float>(load_field(p + fi->offset, fi->datatype, swap)) : 0.f;
      if ((q.x - q.x) == 0.f && (q.y - q.y) == 0.f && (q.z - q.z) == 0.f) cloud.points.push_back(q);
    }
  }
  return cloud;
}

std::vector<std::string> pointcloud2_fields(const PointCloud2& m) {
  std::vector<std::string> out;
  for (const auto& f : m.fields)
    out.push_back(f.name + ":" + type_name(f.datatype) + (f.count > 1 ? "[" + std::to_string(f.count) + "]" : ""));
  return out;
}

}  // namespace dsc::sources
