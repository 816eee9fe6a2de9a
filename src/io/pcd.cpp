// PCD v0.7 reader: DATA ascii and binary; binary_compressed is refused with a clear message.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "dsc/cloud_formats.hpp"
#include "dsc/io.hpp"
#include "file_buffer.hpp"

namespace dsc::io {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

void tokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i == line.size()) break;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    out.push_back(line.substr(start, i - start));
  }
}

// One PCD field (FIELDS/SIZE/TYPE/COUNT) and where it lies in a record.
struct Field {
  std::string name;
  int size = 4;     // bytes of one element
  char type = 'F';  // F float, I signed, U unsigned
  int count = 1;    // elements
  std::size_t offset = 0;  // byte offset of the first element in a binary record
  std::size_t column = 0;  // token index of the first element in an ascii line
};

struct Header {
  std::vector<Field> fields;
  std::size_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::string data;         // "ascii" / "binary" / ...
  std::size_t data_begin = 0;  // byte offset of the first data byte
  std::size_t data_line = 0;   // line number of the DATA line
  std::size_t record = 0;      // bytes of a binary record
  std::size_t columns = 0;     // tokens of an ascii line
};

[[noreturn]] void fail(const fs::path& path, const std::string& what) { throw file_error(path.string(), what); }

std::size_t parse_size(const fs::path& path, std::size_t lineno, std::string_view key, std::string_view tok) {
  std::size_t v = 0;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
    fail(path, "PCD header" + (lineno ? " line " + std::to_string(lineno) : std::string()) + ": " + std::string(key) + " value " +
                   detail::quote(std::string(tok)) + " is not a non-negative integer");
  }
  return v;
}

Header parse_header(const fs::path& path, std::string_view text) {
  Header h;
  std::vector<std::string_view> sizes, types, counts;
  std::size_t fields_line = 0;
  std::size_t pos = 0, lineno = 0;
  bool have_data = false;
  while (pos < text.size() && !have_data) {
    std::size_t end = text.find('\n', pos);
    const bool last = end == std::string::npos;
    if (last) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = last ? end : end + 1;
    ++lineno;
    std::vector<std::string_view> tok;
    tokens(line, tok);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string_view key = tok[0];
    const std::vector<std::string_view> values(tok.begin() + 1, tok.end());
    auto single = [&]() {
      if (values.size() != 1) {
        fail(path, "PCD header line " + std::to_string(lineno) + ": " + std::string(key) + " needs one value");
      }
      return parse_size(path, lineno, key, values[0]);
    };
    if (key == "FIELDS") {
      fields_line = lineno;
      for (auto v : values) h.fields.push_back({std::string(v)});
    } else if (key == "SIZE") {
      sizes = values;
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      counts = values;
    } else if (key == "WIDTH") {
      h.width = single();
      h.have_width = true;
    } else if (key == "HEIGHT") {
      h.height = single();
    } else if (key == "POINTS") {
      h.points = single();
      h.have_points = true;
    } else if (key == "DATA") {
      if (values.size() != 1) fail(path, "PCD header line " + std::to_string(lineno) + ": DATA needs one value");
      h.data = std::string(values[0]);
      h.data_begin = pos;
      h.data_line = lineno;
      have_data = true;
    }
    // VERSION, VIEWPOINT and unknown keys are ignored.
    if (lineno > 1000 && !have_data) break;  // not a PCD header
  }
  if (!have_data) fail(path, "not a PCD file: no DATA line in the header");
  if (h.fields.empty()) fail(path, "PCD header has no FIELDS line");
  const std::size_t n = h.fields.size();
  auto check_len = [&](const std::vector<std::string_view>& v, const char* key, bool required) {
    if (v.empty() && !required) return;
    if (v.size() != n) {
      fail(path, std::string("PCD header: ") + key + " has " + std::to_string(v.size()) + " values for " +
                     std::to_string(n) + " FIELDS (line " + std::to_string(fields_line) + ")");
    }
  };
  check_len(sizes, "SIZE", true);
  check_len(types, "TYPE", true);
  check_len(counts, "COUNT", false);
  for (std::size_t i = 0; i < n; ++i) {
    Field& f = h.fields[i];
    constexpr std::size_t kMaxCount = std::size_t{1} << 20;  // elements of one field: beyond is a broken header
    const std::size_t size = parse_size(path, 0, "SIZE", sizes[i]);
    const std::size_t count = counts.empty() ? 1 : parse_size(path, 0, "COUNT", counts[i]);
    if (count < 1 || count > kMaxCount) fail(path, "PCD field '" + f.name + "': bad COUNT " + std::to_string(count));
    f.size = size <= 8 ? static_cast<int>(size) : 0;
    f.count = static_cast<int>(count);
    f.type = types[i].size() == 1 ? types[i][0] : '?';
    const bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                    ((f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!ok) {
      fail(path, "PCD field '" + f.name + "': unsupported TYPE " + std::string(types[i]) + " with SIZE " +
                     std::string(sizes[i]));
    }
    f.offset = h.record;
    f.column = h.columns;
    h.record += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
    h.columns += static_cast<std::size_t>(f.count);
  }
  if (!h.have_points) {
    if (!h.have_width) fail(path, "PCD header has neither POINTS nor WIDTH");
    if (h.height != 0 && h.width > SIZE_MAX / h.height) {
      fail(path, "PCD header: WIDTH " + std::to_string(h.width) + " x HEIGHT " + std::to_string(h.height) +
                     " overflows a point count");
    }
    h.points = h.width * h.height;
  }
  return h;
}

// Index of the named field, or -1.
int find_field(const Header& h, std::string_view name) {
  for (std::size_t i = 0; i < h.fields.size(); ++i)
    if (h.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

template <typename T>
float load(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return static_cast<float>(v);
}

// Reads one element of `f` from a binary record.
float load_field(const Field& f, const unsigned char* rec) {
  const unsigned char* p = rec + f.offset;
  switch (f.type) {
    case 'F': return f.size == 4 ? load<float>(p) : load<double>(p);
    case 'I':
      switch (f.size) {
        case 1: return load<std::int8_t>(p);
        case 2: return load<std::int16_t>(p);
        case 4: return load<std::int32_t>(p);
        default: return load<std::int64_t>(p);
      }
    default:
      switch (f.size) {
        case 1: return load<std::uint8_t>(p);
        case 2: return load<std::uint16_t>(p);
        case 4: return load<std::uint32_t>(p);
        default: return load<std::uint64_t>(p);
      }
  }
}

bool is_float32(const Header& h, int field, std::size_t offset) {
  const Field& f = h.fields[static_cast<std::size_t>(field)];
  return f.type == 'F' && f.size == 4 && f.offset == offset;
}

}  // namespace

PointCloud read_pcd(const fs::path& path) { return parse_pcd(detail::read_whole(path), path.string()); }

std::vector<std::string> pcd_fields(std::string_view header_bytes, const std::string& name) {
  const Header h = parse_header(name, header_bytes);
  std::vector<std::string> out;
  for (const auto& f : h.fields)
    out.push_back(f.name + ":" + (f.type == 'F' ? "float" : f.type == 'I' ? "int" : "uint") + std::to_string(8 * f.size) +
                  (f.count > 1 ? "[" + std::to_string(f.count) + "]" : ""));
  return out;
}

PointCloud parse_pcd(std::string_view text, const std::string& name) {
  const fs::path path(name);
  const Header h = parse_header(path, text);
  const int fx = find_field(h, "x"), fy = find_field(h, "y"), fz = find_field(h, "z");
  if (fx < 0 || fy < 0 || fz < 0) fail(path, "PCD has no x y z fields");
  int fi = find_field(h, "intensity");
  if (fi < 0) fi = find_field(h, "i");
  const std::size_t n = h.points;
  PointCloud cloud;

  if (h.data == "binary") {
    const std::size_t available = text.size() - h.data_begin;
    if (h.record != 0 && n > available / h.record) {
      const std::string need = n <= SIZE_MAX / h.record ? std::to_string(n * h.record) : std::string("more than 2^64");
      fail(path, "truncated PCD: POINTS " + std::to_string(n) + " needs " + need +
                     " bytes of " + std::to_string(h.record) + "-byte records after the header, the file has " +
                     std::to_string(available));
    }
    const auto* data = reinterpret_cast<const unsigned char*>(text.data() + h.data_begin);
    cloud.points.resize(n);
    if (h.record == sizeof(Point) && fi >= 0 && is_float32(h, fx, 0) && is_float32(h, fy, 4) && is_float32(h, fz, 8) &&
        is_float32(h, fi, 12)) {
      if (n > 0) std::memcpy(cloud.points.data(), data, n * sizeof(Point));  // the common x y z intensity float32 layout
    } else {
      const Field& X = h.fields[static_cast<std::size_t>(fx)];
      const Field& Y = h.fields[static_cast<std::size_t>(fy)];
      const Field& Z = h.fields[static_cast<std::size_t>(fz)];
      for (std::size_t i = 0; i < n; ++i) {
        const unsigned char* rec = data + i * h.record;
        cloud.points[i] = {load_field(X, rec), load_field(Y, rec), load_field(Z, rec),
                           fi >= 0 ? load_field(h.fields[static_cast<std::size_t>(fi)], rec) : 0.f};
      }
    }
    detail::drop_non_finite(cloud.points);
    return cloud;  // bytes after the POINTS records are ignored
  }

  if (h.data == "ascii") {
    const std::size_t cols[4] = {h.fields[static_cast<std::size_t>(fx)].column, h.fields[static_cast<std::size_t>(fy)].column,
                                 h.fields[static_cast<std::size_t>(fz)].column,
                                 fi >= 0 ? h.fields[static_cast<std::size_t>(fi)].column : 0};
    const int wanted = fi >= 0 ? 4 : 3;
    cloud.points.reserve(std::min(n, (text.size() - h.data_begin) / 6 + 1));  // a line takes >= 6 bytes
    std::size_t pos = h.data_begin, lineno = h.data_line, read = 0;
    std::vector<std::string_view> tok;
    while (read < n && pos < text.size()) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      const std::string_view line(text.data() + pos, end - pos);
      pos = end + 1;
      ++lineno;
      tokens(line, tok);
      if (tok.empty()) continue;
      if (tok.size() != h.columns) {
        fail(path, "PCD line " + std::to_string(lineno) + ": expected " + std::to_string(h.columns) + " values, found " +
                       std::to_string(tok.size()));
      }
      float v[4] = {0.f, 0.f, 0.f, 0.f};
      for (int k = 0; k < wanted; ++k) {
        const std::string_view t = tok[cols[k]];
        double d = 0.0;
        const char* b = t.data() + (t[0] == '+' ? 1 : 0);
        const auto r = std::from_chars(b, t.data() + t.size(), d);
        if (r.ec == std::errc::result_out_of_range) {
          d = std::strtod(std::string(t).c_str(), nullptr);  // +-HUGE_VAL (point dropped) or 0 on underflow
        } else if (r.ec != std::errc() || r.ptr != t.data() + t.size()) {
          fail(path, "PCD line " + std::to_string(lineno) + ": " + detail::quote(std::string(t)) + " is not a number");
        }
        v[k] = static_cast<float>(d);
      }
      cloud.points.push_back({v[0], v[1], v[2], v[3]});
      ++read;
    }
    if (read < n) {
      fail(path, "truncated PCD: POINTS " + std::to_string(n) + " but only " + std::to_string(read) +
                     " data lines");
    }
    detail::drop_non_finite(cloud.points);
    return cloud;
  }

  if (h.data == "binary_compressed") {
    fail(path, "PCD DATA binary_compressed is unsupported; convert the file to binary or ascii "
               "(e.g. pcl_convert_pcd_ascii_binary in.pcd out.pcd 1)");
  }
  fail(path, "PCD DATA " + detail::quote(h.data) + " is unknown (expected ascii or binary)");
}

}  // namespace dsc::io
