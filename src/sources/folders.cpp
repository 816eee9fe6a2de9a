// File-per-frame recordings: a folder of scans (*.bin, *.pcd, *.ply), one scan file, MulRan and
// NCLT sequence folders.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <functional>
#include <system_error>

#include "dsc/error.hpp"
#include "dsc/files.hpp"
#include "dsc/cloud_formats.hpp"
#include "dsc/io.hpp"
#include "recording.hpp"

namespace dsc::sources::detail {

namespace {

using Reader = std::function<PointCloud(const fs::path&)>;

class FileSequence : public Recording {
 public:
  FileSequence(std::string name, std::vector<fs::path> files, Reader reader)
      : files_(std::move(files)), reader_(std::move(reader)) {
    name_ = std::move(name);
  }
  std::size_t size() const override { return files_.size(); }
  PointCloud frame(std::size_t i) const override { return reader_(files_.at(i)); }
  const std::vector<fs::path>& files() const { return files_; }

 private:
  std::vector<fs::path> files_;
  Reader reader_;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string ext_of(const fs::path& p) { return lower(p.extension().string()); }

bool is_scan_file(const fs::path& p) {
  const std::string e = ext_of(p);
  return e == ".bin" || e == ".pcd" || e == ".ply";
}

// Files of `dir` accepted by `keep`, in natural name order.
std::vector<fs::path> list_files(const fs::path& dir, const std::function<bool(const fs::path&)>& keep) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw file_error(dir.string(), fs::exists(dir, ec) ? "is not a folder" : "no such folder");
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (keep(e.path())) {
      refuse_special_file(e.path());  // a FIFO named like a scan is refused, not skipped
      if (e.is_regular_file(ec)) out.push_back(e.path());
    }
  if (ec) throw file_error(dir.string(), "cannot list folder: " + ec.message());
  std::sort(out.begin(), out.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
  return out;
}

// Times from numeric file names: "1566535.123" is seconds; an integer name of 18+ digits is
// nanoseconds, 15-17 microseconds, 12-14 milliseconds, 9-11 seconds; shorter integers are frame
// numbers (no time). False when any name is not a number, or the times do not increase.
bool times_from_names(const std::vector<fs::path>& files, std::vector<double>& times, std::string& unit) {
  times.clear();
  std::string u;
  for (const auto& f : files) {
    std::string stem = f.filename().string();
    stem = stem.substr(0, stem.size() - f.extension().string().size());
    if (stem.empty() || stem.find_first_not_of("0123456789.") != std::string::npos ||
        std::count(stem.begin(), stem.end(), '.') > 1)
      return false;
    const bool dot = stem.find('.') != std::string::npos;
    const std::size_t digits = dot ? stem.find('.') : stem.size();
    std::string this_unit;
    double scale = 1;
    if (dot) this_unit = "s";
    else if (digits >= 18) this_unit = "ns", scale = 1e-9;
    else if (digits >= 15) this_unit = "us", scale = 1e-6;
    else if (digits >= 12) this_unit = "ms", scale = 1e-3;
    else if (digits >= 9) this_unit = "s";
    else return false;
    if (!u.empty() && u != this_unit) return false;
    u = this_unit;
    double v = 0;
    if (!dot && digits >= 12) {  // integers beyond 2^53: split so that nanoseconds keep their precision
      std::uint64_t n = 0;
      const auto r = std::from_chars(stem.data(), stem.data() + stem.size(), n);
      if (r.ec != std::errc()) return false;
      const std::uint64_t per = static_cast<std::uint64_t>(1 / scale + 0.5);
      v = static_cast<double>(n / per) + static_cast<double>(n % per) * scale;
    } else {
      const auto r = std::from_chars(stem.data(), stem.data() + stem.size(), v);
      if (r.ec != std::errc()) return false;
      v *= scale;
    }
    if (!times.empty() && v <= times.back()) return false;
    times.push_back(v);
  }
  unit = u;
  return !times.empty();
}

std::string first_bytes(const fs::path& f) { return read_text(f, 65536); }

std::vector<std::string> fields_of(const fs::path& f) {
  const std::string e = ext_of(f);
  try {
    if (e == ".pcd") return io::pcd_fields(first_bytes(f), f.string());
    if (e == ".ply") return io::ply_fields(first_bytes(f), f.string());
  } catch (const Error&) {
    return {"(unreadable header)"};
  }
  return {"x:float32", "y:float32", "z:float32", "intensity:float32"};
}

PointCloud read_scan(const fs::path& f) {
  const std::string e = ext_of(f);
  if (e == ".ply") return io::read_ply(f);
  if (e == ".pcd") return io::read_pcd(f);
  return io::read_kitti_bin(f);
}

OpenedSource finish(std::shared_ptr<FileSequence> seq, const std::string& kind, const fs::path& path,
                    const InputOptions& options, std::string times_origin, std::string poses_origin = "") {
  OpenedSource o;
  o.info.kind = kind;
  o.info.path = path;
  o.info.times = std::move(times_origin);
  o.info.poses = std::move(poses_origin);
  std::string identity = file_identity(path);
  if (!seq->files().empty()) {
    o.info.fields = fields_of(seq->files().front());
    identity += "|" + file_identity(seq->files().front()) + "|" + file_identity(seq->files().back());
  }
  return finish_recording(std::move(seq), std::move(o), options, identity);
}

std::string folder_name(const fs::path& dir) {
  fs::path d = dir.lexically_normal();
  if (d.filename().empty() && d.has_parent_path()) d = d.parent_path();
  std::string n = d.filename().string();
  std::error_code ec;
  if (n.empty() || n == ".") n = fs::absolute(d, ec).lexically_normal().filename().string();
  return n;
}

}  // namespace

OpenedSource open_scan_folder(const fs::path& dir, const InputOptions& options) {
  auto files = list_files(dir, is_scan_file);
  if (files.empty()) throw file_error(dir.string(), "no scan files here (*.bin, *.pcd, *.ply)");
  auto seq = std::make_shared<FileSequence>(folder_name(dir), files, read_scan);
  std::vector<double> times;
  std::string origin, unit;
  std::error_code ec;
  const fs::path times_txt = dir / "times.txt";
  if (fs::exists(times_txt, ec)) {
    times = io::read_times(times_txt);
    if (times.size() != files.size())
      throw file_error(times_txt.string(), std::to_string(times.size()) + " times for " + std::to_string(files.size()) +
                                               " scan files in " + dir.string());
    origin = times_txt.string();
  } else if (times_from_names(files, times, unit)) {
    origin = "file names (" + unit + ")";
  } else {
    times.clear();
    bool all = true;
    for (const auto& f : files) {
      double t = 0;
      if (ext_of(f) != ".ply") {
        all = false;
        break;
      }
      const std::string head = first_bytes(f);
      const auto end = head.find("end_header");
      const auto at = head.find("comment timestamp ");
      if (end == std::string::npos || at == std::string::npos || at > end) {
        all = false;
        break;
      }
      const auto r = std::from_chars(head.data() + at + 18, head.data() + end, t);
      if (r.ec != std::errc()) {
        all = false;
        break;
      }
      times.push_back(t);
    }
    if (all) origin = "PLY headers (comment timestamp)";
    else times.clear();
  }
  Trajectory t;
  t.times = times;
  seq->set_trajectory(t);
  InputOptions opt = options;
  if (opt.poses.empty() && fs::exists(dir / "poses.txt", ec)) {  // KITTI-format ground truth next to the scans
    opt.poses = dir / "poses.txt";
    opt.poses_format = "kitti";
  }
  return finish(seq, "folder", dir, opt, origin.empty() ? "none (10 Hz assumed)" : origin);
}

OpenedSource open_scan_file(const fs::path& file, const InputOptions& options) {
  (void)io::read_cloud(file);  // unreadable input fails here, before any work
  auto seq = std::make_shared<FileSequence>(file.stem().string(), std::vector<fs::path>{file},
                                            [](const fs::path& f) { return io::read_cloud(f); });
  return finish(seq, "file", file, options, "none");
}

namespace {

// A MulRan / NCLT folder: frames SCANS/*.bin named by their time, ground truth in one CSV.
OpenedSource open_dataset(const std::string& kind, const fs::path& dir, const fs::path& scans,
                          const fs::path& gt, Reader reader, const InputOptions& options,
                          std::vector<StampedPose> (*parse)(std::string_view, const std::string&)) {
  auto files = list_files(scans, [](const fs::path& p) { return ext_of(p) == ".bin"; });
  if (files.empty()) throw file_error(scans.string(), "no .bin scans here");
  std::vector<double> times;
  std::string unit;
  if (!times_from_names(files, times, unit))
    throw file_error(scans.string(), "scan files must be named by their timestamp (" + kind + " layout)");
  auto seq = std::make_shared<FileSequence>(folder_name(dir), files, std::move(reader));
  Trajectory t;
  t.times = times;
  seq->set_trajectory(t);
  std::string poses;
  if (options.poses.empty() && !gt.empty()) {
    seq->set_trajectory(match_poses(times, parse(read_text(gt), gt.string()), options.poses_tolerance_s, gt.string()));
    poses = gt.string();
  }
  return finish(seq, kind, dir, options, "file names (" + unit + ")", poses);
}

fs::path find_csv(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix, 0) == 0 && ext_of(e.path()) == ".csv") found.push_back(e.path());
  }
  std::sort(found.begin(), found.end());
  return found.empty() ? fs::path() : found.front();
}

}  // namespace

OpenedSource open_mulran(const fs::path& dir, const InputOptions& options) {
  const fs::path gt = fs::exists(dir / "global_pose.csv") ? dir / "global_pose.csv" : fs::path();
  if (gt.empty() && options.poses.empty())
    throw file_error((dir / "global_pose.csv").string(), "no such file (MulRan's ground truth; or give --poses)");
  return open_dataset("mulran", dir, dir / "Ouster", gt, io::read_kitti_bin, options, parse_mulran_poses);
}

OpenedSource open_nclt(const fs::path& dir, const InputOptions& options) {
  const fs::path gt = find_csv(dir, "groundtruth");
  if (gt.empty() && options.poses.empty())
    throw file_error(dir.string(), "no groundtruth_*.csv here (NCLT's ground truth; or give --poses)");
  return open_dataset("nclt", dir, dir / "velodyne_sync", gt, io::read_nclt_bin, options, parse_nclt_groundtruth);
}

OpenedSource finish_recording(std::shared_ptr<Recording> rec, OpenedSource o, const InputOptions& options,
                              const std::string& identity) {
  std::string id = o.info.kind + "|" + identity + "|" + std::to_string(rec->size());
  if (!options.poses.empty()) {
    rec->set_trajectory(read_ground_truth(options.poses, options.poses_format, options.poses_tolerance_s, rec->times(),
                                          rec->size()));
    o.info.poses = options.poses.string() + " (" + options.poses_format + ")";
    id += "|" + file_identity(options.poses) + "|" + options.poses_format;
  }
  o.label = rec->name();
  o.id = o.info.kind + "-" + o.label + "-" + id_hash(id);
  o.source = std::move(rec);
  return o;
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0, db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t iz = i, jz = j;  // skip leading zeros, then compare by length and digits
      while (iz + 1 < ie && a[iz] == '0') ++iz;
      while (jz + 1 < je && b[jz] == '0') ++jz;
      if (ie - iz != je - jz) return ie - iz < je - jz;
      const int c = a.compare(iz, ie - iz, b, jz, je - jz);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::string file_identity(const fs::path& path) {
  std::error_code ec;
  std::string s = fs::weakly_canonical(path, ec).string();
  if (fs::is_regular_file(path, ec)) {
    s += "|" + std::to_string(fs::file_size(path, ec));
    s += "|" + std::to_string(fs::last_write_time(path, ec).time_since_epoch().count());
  }
  return s;
}

}  // namespace dsc::sources::detail
