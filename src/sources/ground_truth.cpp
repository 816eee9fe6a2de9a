// Ground truth of recordings: TUM, MulRan and NCLT pose files, nearest-time matching, and the
// KITTI / TUM files given with --poses.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "recording.hpp"

namespace dsc::sources {

namespace {

// Numbers of one line, split at spaces, tabs and commas; false when a token is not a number.
bool numbers(std::string_view line, std::vector<double>& out) {
  out.clear();
  std::size_t i = 0;
  auto sep = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
  while (true) {
    while (i < line.size() && sep(line[i])) ++i;
    if (i == line.size()) return true;
    const std::size_t b = i;
    while (i < line.size() && !sep(line[i])) ++i;
    std::string_view t = line.substr(b, i - b);
    if (t[0] == '+') t.remove_prefix(1);
    double v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size()) return false;
    out.push_back(v);
  }
}

// Calls fn(lineno, values) for every line that is not blank or a '#' comment. A first line that
// is not numbers is a CSV header and skipped; any later one is an error.
template <typename Fn>
void for_each_row(std::string_view text, const std::string& name, std::size_t columns, Fn&& fn) {
  std::size_t pos = 0, lineno = 0;
  std::vector<double> v;
  bool first = true;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++lineno;
    const std::size_t k = line.find_first_not_of(" \t\r");
    if (k == std::string_view::npos || line[k] == '#' || line[k] == '%') continue;
    const bool ok = numbers(line, v);
    if (!ok && first) {
      first = false;
      continue;
    }
    first = false;
    if (!ok) throw file_error(name, "line " + std::to_string(lineno) + ": not a row of numbers");
    if (v.size() != columns)
      throw file_error(name, "line " + std::to_string(lineno) + ": expected " + std::to_string(columns) +
                                 " numbers, found " + std::to_string(v.size()));
    fn(lineno, v);
  }
}

}  // namespace

std::vector<StampedPose> parse_tum(std::string_view text, const std::string& name) {
  std::vector<StampedPose> out;
  for_each_row(text, name, 8, [&](std::size_t lineno, const std::vector<double>& v) {
    for (double x : v)
      if (!std::isfinite(x)) throw file_error(name, "line " + std::to_string(lineno) + ": non-finite value");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6) throw file_error(name, "line " + std::to_string(lineno) + ": zero quaternion");
    StampedPose p;
    p.t = v[0];
    p.pose.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
    p.pose.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(p);
  });
  if (out.empty()) throw file_error(name, "no poses (expected lines \"t x y z qx qy qz qw\")");
  return out;
}

std::vector<StampedPose> parse_mulran_poses(std::string_view text, const std::string& name) {
  std::vector<StampedPose> out;
  for_each_row(text, name, 13, [&](std::size_t lineno, const std::vector<double>& v) {
    for (double x : v)
      if (!std::isfinite(x)) throw file_error(name, "line " + std::to_string(lineno) + ": non-finite value");
    StampedPose p;
    p.t = v[0] * 1e-9;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) p.pose(r, c) = v[static_cast<std::size_t>(1 + 4 * r + c)];
    out.push_back(p);
  });
  if (out.empty()) throw file_error(name, "no poses (expected lines \"t_ns,r11,r12,r13,x,...,z\")");
  return out;
}

std::vector<StampedPose> parse_nclt_groundtruth(std::string_view text, const std::string& name) {
  std::vector<StampedPose> out;
  for_each_row(text, name, 7, [&](std::size_t, const std::vector<double>& v) {
    for (double x : v)
      if (!std::isfinite(x)) return;  // NCLT's ground truth has NaN rows where it lost the fix
    StampedPose p;
    p.t = v[0] * 1e-6;
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(v[6], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    p.pose.topLeftCorner<3, 3>() = R;
    p.pose.topRightCorner<3, 1>() = Eigen::Vector3d(v[1], v[2], v[3]);
    out.push_back(p);
  });
  if (out.empty()) throw file_error(name, "no finite poses (expected lines \"utime,x,y,z,roll,pitch,yaw\")");
  return out;
}

namespace detail {

Eigen::Matrix4d lidar_axes_tr() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return T;
}

Trajectory match_poses(const std::vector<double>& times, std::vector<StampedPose> poses, double tolerance_s,
                       const std::string& file) {
  std::stable_sort(poses.begin(), poses.end(), [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  Trajectory traj;
  traj.Tr = lidar_axes_tr();
  const Eigen::Matrix4d Tinv = traj.Tr.inverse();
  std::size_t missing = 0, first_missing = 0;
  double first_dt = 0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    auto it = std::lower_bound(poses.begin(), poses.end(), t, [](const StampedPose& p, double v) { return p.t < v; });
    std::size_t best = poses.size();
    double dt = INFINITY;
    if (it != poses.end()) {
      best = static_cast<std::size_t>(it - poses.begin());
      dt = it->t - t;
    }
    if (it != poses.begin() && t - std::prev(it)->t < dt) {
      best = static_cast<std::size_t>(it - poses.begin()) - 1;
      dt = t - poses[best].t;
    }
    if (!(dt <= tolerance_s)) {
      if (missing++ == 0) {
        first_missing = i;
        first_dt = dt;
      }
      continue;
    }
    traj.camera_poses.push_back(traj.Tr * poses[best].pose * Tinv);
  }
  if (missing) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%zu of %zu frames have no pose within %.3g s (first: frame %zu at t = %.6f s, nearest pose %.3g s "
                  "away); the poses span %.6f .. %.6f s, the frames %.6f .. %.6f s (check the time base, or "
                  "raise --poses-tolerance)",
                  missing, times.size(), tolerance_s, first_missing, times[first_missing], first_dt,
                  poses.front().t, poses.back().t, times.front(), times.back());
    throw file_error(file, buf);
  }
  traj.times = times;
  return traj;
}

Trajectory read_ground_truth(const fs::path& file, const std::string& format, double tolerance_s,
                             const std::vector<double>& times, std::size_t frames) {
  if (format == "tum") {
    if (times.size() != frames || frames == 0)
      throw file_error(file.string(), "TUM poses are matched to frames by time, and the input has no timestamps");
    return match_poses(times, parse_tum(read_text(file), file.string()), tolerance_s, file.string());
  }
  if (format != "kitti") throw Error("--poses-format must be kitti or tum, not '" + format + "'");
  Trajectory traj;
  traj.camera_poses = io::read_poses(file);
  if (traj.camera_poses.size() != frames)
    throw file_error(file.string(), std::to_string(traj.camera_poses.size()) + " poses for " + std::to_string(frames) +
                                        " frames (a KITTI pose file has one line per frame, in order)");
  const fs::path calib = file.parent_path() / "calib.txt";
  std::error_code ec;
  if (fs::exists(calib, ec)) {
    traj.Tr = io::read_calib_tr(calib);
  } else {
    traj.Tr = lidar_axes_tr();
    const Eigen::Matrix4d Tinv = traj.Tr.inverse();
    for (auto& P : traj.camera_poses) P = traj.Tr * P * Tinv;
  }
  if (times.size() == frames) {
    traj.times = times;
  } else {
    for (std::size_t i = 0; i < frames; ++i) traj.times.push_back(0.1 * static_cast<double>(i));
  }
  return traj;
}

std::string read_text(const fs::path& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw file_error(path.string(), fs::exists(path, ec) ? "is not a file" : "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw file_error(path.string(), "cannot open");
  const auto size = static_cast<std::size_t>(fs::file_size(path, ec));
  std::string s(std::min(size, max_bytes), '\0');
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

}  // namespace detail

}  // namespace dsc::sources
