// KITTI ground truth text files: poses.txt, times.txt, calib.txt, and their writers.
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "dsc/atomic_file.hpp"
#include "dsc/io.hpp"
#include "file_buffer.hpp"

namespace dsc::io {

namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Calls fn(line_number, line) for every line but trailing blank ones; a blank line followed by
// more data is an error (it would shift every later frame index).
template <typename Fn>
void for_each_line(const fs::path& path, const std::string& text, Fn&& fn) {
  std::size_t pos = 0;
  std::size_t lineno = 0;
  std::size_t blank_line = 0;  // first blank line not yet followed by data
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    ++lineno;
    pos = end + 1;
    std::size_t k = 0;
    while (k < line.size() && is_space(line[k])) ++k;
    if (k == line.size()) {
      if (blank_line == 0) blank_line = lineno;
      continue;
    }
    if (blank_line != 0) throw file_error(path.string(), "line " + std::to_string(blank_line) + ": empty line");
    fn(lineno, line);
  }
}

// Parses the whitespace-separated numbers of `line` into `out` (cleared first).
void parse_numbers(const fs::path& path, std::size_t lineno, std::string_view line, std::vector<double>& out) {
  out.clear();
  const char* p = line.data();
  const char* end = p + line.size();
  while (true) {
    while (p < end && is_space(*p)) ++p;
    if (p == end) break;
    const char* tok = p;
    while (p < end && !is_space(*p)) ++p;
    const char* num = (*tok == '+') ? tok + 1 : tok;  // from_chars does not take a leading '+'
    double v = 0.0;
    const auto r = std::from_chars(num, p, v);
    if (r.ec != std::errc() || r.ptr != p) {
      throw file_error(path.string(), "line " + std::to_string(lineno) + ": " +
                                          detail::quote(std::string(tok, p)) + " is not a number");
    }
    if (!std::isfinite(v)) {
      throw file_error(path.string(), "line " + std::to_string(lineno) + ": non-finite value " +
                                          detail::quote(std::string(tok, p)));
    }
    out.push_back(v);
  }
}

Eigen::Matrix4d matrix_3x4(const std::vector<double>& v, std::size_t first) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[first + static_cast<std::size_t>(4 * r + c)];
  return m;
}

// Shortest decimal text that reads back as exactly the same double.
void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_3x4(std::string& out, const Eigen::Matrix4d& m) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      if (r + c > 0) out += ' ';
      append_number(out, m(r, c));
    }
}

void check_finite(const fs::path& path, const Eigen::Matrix4d& m, const char* what) {
  if (!m.allFinite()) throw Error(path.string() + ": refusing to write a non-finite " + what, Error::Kind::Internal);
}

}  // namespace

namespace {

// A text file of `numbers` numbers a line, each line turned into a T by make(values).
template <typename T, typename Make>
std::vector<T> read_rows(const fs::path& path, std::size_t numbers, const char* what, std::size_t typical_line,
                         Make make) {
  const std::string text = detail::read_whole(path);
  std::vector<T> rows;
  rows.reserve(text.size() / typical_line + 1);
  std::vector<double> v;
  for_each_line(path, text, [&](std::size_t lineno, std::string_view line) {
    parse_numbers(path, lineno, line, v);
    if (v.size() != numbers) {
      throw file_error(path.string(), "line " + std::to_string(lineno) + ": expected " + std::to_string(numbers) +
                                          (numbers == 1 ? " number (" : " numbers (") + what + "), found " +
                                          std::to_string(v.size()));
    }
    rows.push_back(make(v));
  });
  return rows;
}

}  // namespace

std::vector<Eigen::Matrix4d> read_poses(const fs::path& path) {
  return read_rows<Eigen::Matrix4d>(path, 12, "a 3x4 pose", 120,
                                    [](const std::vector<double>& v) { return matrix_3x4(v, 0); });
}

std::vector<double> read_times(const fs::path& path) {
  return read_rows<double>(path, 1, "a time in seconds", 13, [](const std::vector<double>& v) { return v[0]; });
}

Eigen::Matrix4d read_calib_tr(const fs::path& path) {
  const std::string text = detail::read_whole(path);
  bool found = false;
  Eigen::Matrix4d Tr = Eigen::Matrix4d::Identity();
  std::vector<double> v;
  std::size_t pos = 0;
  std::size_t lineno = 0;
  while (pos < text.size() && !found) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++lineno;
    std::size_t k = 0;
    while (k < line.size() && is_space(line[k])) ++k;
    line.remove_prefix(k);
    // KITTI odometry writes "Tr:", the object benchmark "Tr_velo_to_cam:".
    for (std::string_view key : {std::string_view("Tr:"), std::string_view("Tr_velo_to_cam:")}) {
      if (line.substr(0, key.size()) == key) {
        parse_numbers(path, lineno, line.substr(key.size()), v);
        if (v.size() != 12) {
          throw file_error(path.string(), "line " + std::to_string(lineno) + ": expected 12 numbers after " +
                                              std::string(key) + ", found " + std::to_string(v.size()));
        }
        Tr = matrix_3x4(v, 0);
        found = true;
        break;
      }
    }
  }
  if (!found) throw file_error(path.string(), "no 'Tr:' line (velodyne -> camera 0 calibration)");
  return Tr;
}

void write_poses(const fs::path& path, const std::vector<Eigen::Matrix4d>& poses) {
  std::string out;
  out.reserve(poses.size() * 200);
  for (const auto& P : poses) {
    check_finite(path, P, "pose");
    append_3x4(out, P);
    out += '\n';
  }
  write_file_atomic(path, out);
}

void write_times(const fs::path& path, const std::vector<double>& times) {
  std::string out;
  out.reserve(times.size() * 24);
  for (double t : times) {
    if (!std::isfinite(t)) throw Error(path.string() + ": refusing to write a non-finite time", Error::Kind::Internal);
    append_number(out, t);
    out += '\n';
  }
  write_file_atomic(path, out);
}

void write_calib_tr(const fs::path& path, const Eigen::Matrix4d& Tr) {
  check_finite(path, Tr, "calibration");
  std::string out = "Tr: ";
  append_3x4(out, Tr);
  out += '\n';
  write_file_atomic(path, out);
}

Trajectory read_trajectory(const fs::path& sequence_dir) {
  Trajectory t;
  const fs::path poses = sequence_dir / "poses.txt";
  const fs::path times = sequence_dir / "times.txt";
  const fs::path calib = sequence_dir / "calib.txt";
  t.camera_poses = read_poses(poses);
  t.times = read_times(times);
  if (t.times.size() != t.camera_poses.size()) {
    throw file_error(times.string(), std::to_string(t.times.size()) + " times but " + poses.string() + " has " +
                                         std::to_string(t.camera_poses.size()) + " poses");
  }
  std::error_code ec;
  if (fs::exists(calib, ec)) t.Tr = read_calib_tr(calib);
  return t;
}

}  // namespace dsc::io
