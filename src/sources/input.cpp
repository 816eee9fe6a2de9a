// open_input: the kind of a path, and the opener of each kind.
#include <algorithm>
#include <cctype>
#include <system_error>

#include "dsc/error.hpp"
#include "recording.hpp"

namespace dsc::sources {

namespace {

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

bool has_file_with(const fs::path& dir, const std::string& ext) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (lower_ext(e.path()) == ext) return true;
  return false;
}

bool has_file_ending(const fs::path& dir, const std::string& ending) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string n = e.path().filename().string();
    std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (n.size() > ending.size() && n.compare(n.size() - ending.size(), ending.size(), ending) == 0) return true;
  }
  return false;
}

bool has_csv_prefix(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix, 0) == 0 && lower_ext(e.path()) == ".csv") return true;
  }
  return false;
}

std::string format_list() {
  std::string s;
  for (const auto& f : input_formats()) s += (s.empty() ? "" : ", ") + f;
  return s;
}

}  // namespace

const std::vector<std::string>& input_formats() {
  static const std::vector<std::string> formats = {"kitti", "folder", "file", "rosbag", "ros2", "mcap", "mulran", "nclt"};
  return formats;
}

std::string detect_format(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw file_error(path.string(), "no such file or folder");
  if (fs::is_directory(path, ec)) {
    if (fs::exists(path / "metadata.yaml", ec))  // a ROS 2 bag: MCAP or sqlite storage (compressed by file or not)
      return has_file_with(path, ".mcap") || has_file_ending(path, ".mcap.zstd") ? "mcap" : "ros2";
    if (fs::is_directory(path / "Ouster", ec)) return "mulran";
    if (fs::is_directory(path / "velodyne_sync", ec)) return "nclt";
    if (fs::is_directory(path / "velodyne", ec) || fs::exists(path / "poses.txt", ec)) {
      // A folder with poses.txt but PCD / PLY scans is a folder of scans with KITTI ground truth.
      if (!fs::is_directory(path / "velodyne", ec) && !has_file_with(path, ".bin")) return "folder";
      return "kitti";
    }
    fs::path d = path.lexically_normal();
    if (d.filename().empty()) d = d.parent_path();
    if (d.filename() == "velodyne") return "kitti";
    if (has_file_with(path, ".db3")) return "ros2";
    if (has_file_with(path, ".bin") || has_file_with(path, ".pcd") || has_file_with(path, ".ply")) return "folder";
    if (has_csv_prefix(path, "groundtruth")) return "nclt";
    throw file_error(path.string(), "cannot tell what this folder holds (no velodyne/, Ouster/, velodyne_sync/, "
                                    "metadata.yaml, *.db3 or scan files *.bin/*.pcd/*.ply); --format forces a kind (" +
                                        format_list() + ")");
  }
  const std::string e = lower_ext(path);
  if (e == ".bag") return "rosbag";
  if (e == ".db3") return "ros2";
  if (e == ".zstd" && lower_ext(path.stem()) == ".db3") return "ros2";  // a ROS 2 storage file compressed by file
  if (e == ".zstd" && lower_ext(path.stem()) == ".mcap") return "mcap";
  if (e == ".mcap") return "mcap";
  if (e == ".bin" || e == ".pcd" || e == ".ply") return "file";
  throw file_error(path.string(), "unknown kind of input (known: .bag, .db3, .db3.zstd, .mcap, .mcap.zstd, .bin/.pcd/.ply scans, or a folder); "
                                  "--format forces a kind (" + format_list() + ")");
}

OpenedSource open_input(const fs::path& path, const InputOptions& options) {
  const std::string kind = options.format.empty() ? detect_format(path) : options.format;
  if (std::find(input_formats().begin(), input_formats().end(), kind) == input_formats().end())
    throw Error("--format must be one of " + format_list() + ", not '" + kind + "'");
  if (!options.topic.empty() && kind != "rosbag" && kind != "ros2" && kind != "mcap")
    throw Error("--topic applies to bags (rosbag, ros2, mcap), and " + path.string() + " is " + kind);
  if (kind == "kitti") {
    if (options.poses.empty()) return open_kitti(path, options.allow_sparse);
    std::error_code ec;
    if (fs::exists(path / "poses.txt", ec))
      throw file_error((path / "poses.txt").string(), "this KITTI folder has its own ground truth; --poses is for inputs without");
    return detail::open_scan_folder(fs::is_directory(path / "velodyne", ec) ? path / "velodyne" : path, options);
  }
  if (kind == "folder") return detail::open_scan_folder(path, options);
  if (kind == "file") return detail::open_scan_file(path, options);
  if (kind == "rosbag") return detail::open_rosbag(path, options);
  if (kind == "ros2") return detail::open_ros2(path, options);
  if (kind == "mcap") return detail::open_mcap(path, options);
  if (kind == "mulran") return detail::open_mulran(path, options);
  return detail::open_nclt(path, options);
}

}  // namespace dsc::sources
