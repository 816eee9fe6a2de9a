// Time-stamped ground truth text: TUM trajectories (parse_tum), MulRan global_pose.csv
// (parse_mulran_poses), NCLT groundtruth_*.csv (parse_nclt_groundtruth). The same text goes
// through all three. Contract: a clean refusal naming the file, or at least one pose, every pose
// and time finite, the last row [0 0 0 1]; TUM and NCLT rotations orthonormal (from quaternions
// and angles; MulRan's matrices are taken as stored).
#include <cmath>
#include <string_view>
#include <vector>

#include "dsc/sources/parse.hpp"
#include "fuzz_util.hpp"

namespace {

void check(const std::vector<dsc::sources::StampedPose>& poses, bool rotation, const char* reader) {
  using dsc::fuzz::finding;
  if (poses.empty()) finding(std::string(reader) + " returned no poses");
  for (const auto& p : poses) {
    if (!std::isfinite(p.t) || !p.pose.allFinite()) finding(std::string(reader) + " returned a non-finite pose or time");
    if (p.pose.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) finding(std::string(reader) + ": last row is not 0 0 0 1");
    const Eigen::Matrix3d R = p.pose.topLeftCorner<3, 3>();
    if (rotation && !(R.transpose() * R).isIdentity(1e-6)) finding(std::string(reader) + " returned a rotation that is not orthonormal");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<sources::StampedPose> poses;
  if (fuzz::accepts("poses.txt", [&] { poses = sources::parse_tum(text, "poses.txt"); })) check(poses, true, "parse_tum");
  if (fuzz::accepts("poses.csv", [&] { poses = sources::parse_mulran_poses(text, "poses.csv"); }))
    check(poses, false, "parse_mulran_poses");
  if (fuzz::accepts("poses.csv", [&] { poses = sources::parse_nclt_groundtruth(text, "poses.csv"); }))
    check(poses, true, "parse_nclt_groundtruth");
  return 0;
}
