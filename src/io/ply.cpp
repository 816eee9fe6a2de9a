// PLY point clouds (ascii, binary_little_endian, binary_big_endian): the vertex element's x y z
// (float or double, or any integer type) and optional intensity.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "dsc/byte_order.hpp"
#include "dsc/cloud_formats.hpp"
#include "dsc/io.hpp"
#include "file_buffer.hpp"

namespace dsc::io {

namespace {

enum class Format { Ascii, Little, Big };

struct Property {
  std::string name;
  int size = 4;          // bytes of one value
  char kind = 'f';       // f float, i signed, u unsigned
  bool list = false;     // "property list COUNT_TYPE VALUE_TYPE name"
  int count_size = 1;    // list: bytes of the count
  char count_kind = 'u';
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t data_begin = 0;
  std::size_t data_line = 0;
  bool have_time = false;
  double time = 0;
};

[[noreturn]] void fail(const std::string& name, const std::string& what) { throw file_error(name, what); }

bool type_of(std::string_view t, int& size, char& kind) {
  struct T { const char* n; int s; char k; };
  static const T types[] = {{"char", 1, 'i'},   {"int8", 1, 'i'},    {"uchar", 1, 'u'},   {"uint8", 1, 'u'},
                            {"short", 2, 'i'},  {"int16", 2, 'i'},   {"ushort", 2, 'u'},  {"uint16", 2, 'u'},
                            {"int", 4, 'i'},    {"int32", 4, 'i'},   {"uint", 4, 'u'},    {"uint32", 4, 'u'},
                            {"float", 4, 'f'},  {"float32", 4, 'f'}, {"double", 8, 'f'},  {"float64", 8, 'f'}};
  for (const auto& x : types)
    if (t == x.n) {
      size = x.s;
      kind = x.k;
      return true;
    }
  return false;
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i == line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    out.push_back(line.substr(b, i - b));
  }
  return out;
}

bool parse_double(std::string_view t, double& v) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == t.data() + t.size()) {
    v = std::strtod(std::string(t).c_str(), nullptr);
    return true;
  }
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

Header parse_header(std::string_view bytes, const std::string& name) {
  Header h;
  if (bytes.substr(0, 3) != "ply" || (bytes.size() > 3 && bytes[3] != '\n' && bytes[3] != '\r'))
    fail(name, "not a PLY file (no \"ply\" magic line)");
  std::size_t pos = 0, lineno = 0;
  bool have_format = false;
  while (true) {
    if (pos >= bytes.size()) fail(name, "PLY header has no end_header line");
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) fail(name, "PLY header has no end_header line");
    const std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++lineno;
    if (lineno > 10000) fail(name, "PLY header longer than 10000 lines");
    const auto w = words(line);
    if (w.empty() || lineno == 1) continue;
    const std::string where = "PLY header line " + std::to_string(lineno) + ": ";
    if (w[0] == "format") {
      if (w.size() < 2) fail(name, where + "format needs a value");
      if (w[1] == "ascii") h.format = Format::Ascii;
      else if (w[1] == "binary_little_endian") h.format = Format::Little;
      else if (w[1] == "binary_big_endian") h.format = Format::Big;
      else fail(name, where + "unknown format " + detail::quote(std::string(w[1])));
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) fail(name, where + "element needs a name and a count");
      Element e;
      e.name = std::string(w[1]);
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size())
        fail(name, where + "element count " + detail::quote(std::string(w[2])) + " is not a non-negative integer");
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) fail(name, where + "property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        p.list = true;
        if (!type_of(w[2], p.count_size, p.count_kind) || p.count_kind == 'f' || !type_of(w[3], p.size, p.kind))
          fail(name, where + "bad list property types");
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!type_of(w[1], p.size, p.kind)) fail(name, where + "unknown property type " + detail::quote(std::string(w[1])));
        p.name = std::string(w[2]);
      } else {
        fail(name, where + "a property needs a type and a name");
      }
      h.elements.back().props.push_back(std::move(p));
    } else if (w[0] == "comment" || w[0] == "obj_info") {
      // "comment timestamp 1566535.123" (seconds): the scan's time. A comment is free text: one
      // whose word is not a finite number (other prose, or 6e17357645) gives no time.
      if (w.size() >= 3 && (w[1] == "timestamp" || w[1] == "time" || w[1] == "stamp")) {
        double t = 0;
        if (parse_double(w[2], t) && std::isfinite(t)) {
          h.have_time = true;
          h.time = t;
        }
      }
    } else if (w[0] == "end_header") {
      h.data_begin = pos;
      h.data_line = lineno;
      break;
    } else {
      fail(name, where + "unknown keyword " + detail::quote(std::string(w[0])));
    }
  }
  if (!have_format) fail(name, "PLY header has no format line");
  return h;
}

double load_value(const unsigned char* p, int size, char kind, bool swap) {
  switch (kind) {
    case 'f': return size == 4 ? double(load_bytes<float>(p, swap)) : load_bytes<double>(p, swap);
    case 'i':
      switch (size) {
        case 1: return load_bytes<std::int8_t>(p, swap);
        case 2: return load_bytes<std::int16_t>(p, swap);
        default: return load_bytes<std::int32_t>(p, swap);
      }
    default:
      switch (size) {
        case 1: return load_bytes<std::uint8_t>(p, swap);
        case 2: return load_bytes<std::uint16_t>(p, swap);
        default: return load_bytes<std::uint32_t>(p, swap);
      }
  }
}

int find_prop(const Element& e, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (std::size_t i = 0; i < e.props.size(); ++i)
      if (!e.props[i].list && e.props[i].name == n) return static_cast<int>(i);
  return -1;
}

}  // namespace

PointCloud parse_ply(std::string_view bytes, const std::string& name, double* time) {
  const Header h = parse_header(bytes, name);
  std::size_t vi = h.elements.size();
  for (std::size_t k = 0; k < h.elements.size(); ++k)
    if (h.elements[k].name == "vertex") {
      vi = k;
      break;
    }
  if (vi == h.elements.size()) fail(name, "PLY has no vertex element");
  const Element& V = h.elements[vi];
  const int px = find_prop(V, {"x"}), py = find_prop(V, {"y"}), pz = find_prop(V, {"z"});
  if (px < 0 || py < 0 || pz < 0) fail(name, "PLY vertex element has no x y z properties");
  const int pi = find_prop(V, {"intensity", "scalar_intensity", "scalar_Intensity", "reflectance", "i"});
  const int wanted[4] = {px, py, pz, pi};
  PointCloud cloud;
  if (time && h.have_time) *time = h.time;
  const std::string_view data = bytes.substr(h.data_begin);

  if (h.format == Format::Ascii) {
    std::size_t pos = 0, lineno = h.data_line;
    auto next_line = [&](std::vector<std::string_view>& w) {
      while (pos < data.size()) {
        std::size_t end = data.find('\n', pos);
        if (end == std::string_view::npos) end = data.size();
        w = words(data.substr(pos, end - pos));
        pos = end + 1;
        ++lineno;
        if (!w.empty()) return true;
      }
      return false;
    };
    std::vector<std::string_view> w;
    for (std::size_t k = 0; k <= vi; ++k) {
      const Element& e = h.elements[k];
      if (k == vi) cloud.points.reserve(std::min(e.count, data.size() / 6 + 1));
      for (std::size_t n = 0; n < e.count; ++n) {
        if (!next_line(w)) {
          fail(name, "truncated PLY: element " + e.name + " " + std::to_string(e.count) + " but only " +
                         std::to_string(n) + " data lines");
        }
        if (k != vi) continue;  // elements before the vertices: one line each
        if (w.size() != e.props.size()) {
          fail(name, "PLY line " + std::to_string(lineno) + ": expected " + std::to_string(e.props.size()) +
                         " values, found " + std::to_string(w.size()));
        }
        float v[4] = {0, 0, 0, 0};
        for (int c = 0; c < 4; ++c) {
          if (wanted[c] < 0) continue;
          double d = 0;
          if (!parse_double(w[static_cast<std::size_t>(wanted[c])], d))
            fail(name, "PLY line " + std::to_string(lineno) + ": " +
                           detail::quote(std::string(w[static_cast<std::size_t>(wanted[c])])) + " is not a number");
          v[c] = static_cast<float>(d);
        }
        cloud.points.push_back({v[0], v[1], v[2], v[3]});
      }
    }
    detail::drop_non_finite(cloud.points);
    return cloud;
  }

  const bool swap = h.format == Format::Big;
  const auto* base = reinterpret_cast<const unsigned char*>(data.data());
  std::size_t pos = 0;
  auto need = [&](std::size_t n, const Element& e, std::size_t item) {
    if (data.size() - pos < n) {
      fail(name, "truncated PLY: element " + e.name + " " + std::to_string(e.count) + " ends after " +
                     std::to_string(item) + " items (" + std::to_string(data.size()) +
                     " bytes after the header)");
    }
  };
  for (std::size_t k = 0; k <= vi; ++k) {
    const Element& e = h.elements[k];
    bool fixed = true;
    std::size_t record = 0;
    std::vector<std::size_t> offset(e.props.size());
    for (std::size_t p = 0; p < e.props.size(); ++p) {
      offset[p] = record;
      fixed = fixed && !e.props[p].list;
      record += static_cast<std::size_t>(e.props[p].size);
    }
    if (fixed) {
      if (record != 0 && e.count > (data.size() - pos) / record) {
        fail(name, "truncated PLY: element " + e.name + " " + std::to_string(e.count) + " needs " +
                       std::to_string(record) + "-byte records, the file has " + std::to_string(data.size() - pos) +
                       " bytes left after the header");
      }
      if (k == vi) {
        cloud.points.resize(e.count);
        for (std::size_t n = 0; n < e.count; ++n) {
          const unsigned char* rec = base + pos + n * record;
          float v[4] = {0, 0, 0, 0};
          for (int c = 0; c < 4; ++c) {
            if (wanted[c] < 0) continue;
            const Property& p = e.props[static_cast<std::size_t>(wanted[c])];
            v[c] = static_cast<float>(load_value(rec + offset[static_cast<std::size_t>(wanted[c])], p.size, p.kind, swap));
          }
          cloud.points[n] = {v[0], v[1], v[2], v[3]};
        }
      }
      pos += e.count * record;
      continue;
    }
    if (k == vi) fail(name, "PLY vertex element with list properties is not supported");
    for (std::size_t n = 0; n < e.count; ++n) {  // faces and the like before the vertices: skipped
      for (const Property& p : e.props) {
        if (!p.list) {
          need(static_cast<std::size_t>(p.size), e, n);
          pos += static_cast<std::size_t>(p.size);
          continue;
        }
        need(static_cast<std::size_t>(p.count_size), e, n);
        const double c = load_value(base + pos, p.count_size, p.count_kind, swap);
        pos += static_cast<std::size_t>(p.count_size);
        // A count read from the file: negative, fractional, NaN or larger than the file is refused
        // before it becomes a size.
        if (!(c >= 0.0 && c <= static_cast<double>(data.size())) || c != std::floor(c))
          fail(name, "PLY list count " + std::to_string(c) + " is not a size within the file");
        const auto items = static_cast<std::size_t>(c);
        need(items * static_cast<std::size_t>(p.size), e, n);
        pos += items * static_cast<std::size_t>(p.size);
      }
    }
  }
  detail::drop_non_finite(cloud.points);
  return cloud;  // bytes after the vertices (faces, trailing data) are ignored
}

PointCloud read_ply(const fs::path& path, double* time) { return parse_ply(detail::read_whole(path), path.string(), time); }

std::vector<std::string> ply_fields(std::string_view header_bytes, const std::string& name) {
  const Header h = parse_header(header_bytes, name);
  std::vector<std::string> out;
  for (const auto& e : h.elements)
    if (e.name == "vertex")
      for (const auto& p : e.props)
        out.push_back(p.name + ":" + (p.kind == 'f' ? "float" : p.kind == 'i' ? "int" : "uint") +
                      std::to_string(8 * p.size) + (p.list ? "[]" : ""));
  return out;
}

}  // namespace dsc::io
