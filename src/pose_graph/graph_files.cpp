// g2o and TUM files of pose graphs and trajectories.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <Eigen/Geometry>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/pose_graph.hpp"

namespace dsc {

namespace {

void put_pose(std::ostream& o, const Eigen::Matrix4d& T) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  const Eigen::Quaterniond u = (q.w() < 0 ? Eigen::Quaterniond(-q.coeffs()) : q).normalized();
  o << T(0, 3) << ' ' << T(1, 3) << ' ' << T(2, 3) << ' ' << u.x() << ' ' << u.y() << ' ' << u.z() << ' ' << u.w();
}

Eigen::Matrix4d pose_of(const double* v) {  // x y z qx qy qz qw
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() << v[0], v[1], v[2];
  return T;
}

// Reads `count` finite numbers from `in`; false when the line has fewer or a bad one.
bool numbers(std::istringstream& in, double* out, int count) {
  for (int i = 0; i < count; ++i)
    if (!(in >> out[i]) || !std::isfinite(out[i])) return false;
  return true;
}

Error line_error(const std::filesystem::path& path, std::size_t line, const std::string& what) {
  return file_error(path.string(), "line " + std::to_string(line) + ": " + what);
}

// g2o's EDGE_SE3:QUAT error is [translation, vec(q)] of measured^-1 * (T_from^-1 T_to), the
// quaternion taken with w >= 0: vec(q) = sin(theta/2) axis, half the rotation vector phi to first
// order. PoseEdge's information is per radian of phi, so chi2 = [t, phi]' I [t, phi]
// = [t, vec q]' (D I D) [t, vec q] with D = diag(1, 1, 1, 2, 2, 2): g2o's information is D I D
// (rotation block x4, translation-rotation blocks x2). Scaling by powers of two is exact.
Information6 g2o_scaling(const Information6& I, double rotation_factor) {
  Information6 out = I;
  out.topRightCorner<3, 3>() *= rotation_factor;
  out.bottomLeftCorner<3, 3>() *= rotation_factor;
  out.bottomRightCorner<3, 3>() *= rotation_factor * rotation_factor;
  return out;
}

}  // namespace

void write_g2o(const std::filesystem::path& path, const PoseGraph& g) {
  AtomicFile f(path);
  auto& o = f.stream();
  o.precision(17);
  for (std::size_t i = 0; i < g.poses.size(); ++i) {
    o << "VERTEX_SE3:QUAT " << i << ' ';
    put_pose(o, g.poses[i]);
    o << '\n';
  }
  if (!g.poses.empty()) o << "FIX 0\n";  // optimize_pose_graph holds vertex 0
  for (const PoseEdge& e : g.edges) {
    o << "EDGE_SE3:QUAT " << e.from << ' ' << e.to << ' ';
    put_pose(o, e.measurement);
    const Information6 info = g2o_scaling(e.information, 2.0);
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) o << ' ' << info(r, c);
    o << '\n';
  }
  f.commit();
}

PoseGraph read_g2o(const std::filesystem::path& path, bool loop_if_not_consecutive) {
  std::istringstream file(read_file(path));
  PoseGraph g;
  std::vector<bool> seen;
  std::string text;
  std::size_t ln = 0;
  while (std::getline(file, text)) {
    ++ln;
    std::istringstream in(text);
    std::string tag;
    if (!(in >> tag) || tag[0] == '#') continue;
    if (tag == "VERTEX_SE3:QUAT") {
      long long id = -1;
      double v[7];
      if (!(in >> id) || id < 0 || !numbers(in, v, 7)) throw line_error(path, ln, "a VERTEX_SE3:QUAT needs an id >= 0 and 7 numbers");
      if (std::size_t(id) >= g.poses.size()) {
        g.poses.resize(std::size_t(id) + 1, Eigen::Matrix4d::Identity());
        seen.resize(std::size_t(id) + 1, false);
      }
      if (seen[std::size_t(id)]) throw line_error(path, ln, "vertex " + std::to_string(id) + " given twice");
      seen[std::size_t(id)] = true;
      g.poses[std::size_t(id)] = pose_of(v);
    } else if (tag == "EDGE_SE3:QUAT") {
      long long a = -1, b = -1;
      double v[7 + 21];
      if (!(in >> a >> b) || a < 0 || b < 0 || !numbers(in, v, 28))
        throw line_error(path, ln, "an EDGE_SE3:QUAT needs two ids >= 0, 7 pose numbers and 21 information values");
      PoseEdge e;
      e.from = std::size_t(a);
      e.to = std::size_t(b);
      e.measurement = pose_of(v);
      int k = 7;
      Information6 info;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) info(r, c) = info(c, r) = v[k++];
      e.information = g2o_scaling(info, 0.5);
      e.loop = loop_if_not_consecutive && (a > b ? a - b : b - a) != 1;
      g.edges.push_back(e);
    } else if (tag == "FIX") {
      // g2o's "FIX id ...": the vertices held constant. optimize_pose_graph holds vertex 0 only.
      long long id = -1;
      int count = 0;
      while (in >> id) {
        if (id != 0)
          throw line_error(path, ln, "FIX " + std::to_string(id) + ": only vertex 0 can be fixed (optimize_pose_graph "
                                     "holds vertex 0)");
        ++count;
      }
      if (count == 0 || !in.eof()) throw line_error(path, ln, "FIX needs vertex ids");
    } else {
      throw line_error(path, ln, "unknown record '" + tag + "' (this reader knows VERTEX_SE3:QUAT, EDGE_SE3:QUAT and FIX)");
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i)
    if (!seen[i]) throw file_error(path.string(), "vertex " + std::to_string(i) + " is missing (ids must be 0..n-1)");
  for (const auto& e : g.edges)
    if (e.from >= g.poses.size() || e.to >= g.poses.size())
      throw file_error(path.string(), "an edge names vertex " + std::to_string(std::max(e.from, e.to)) + ", which is not given");
  return g;
}

void write_tum(const std::filesystem::path& path, const TimedPoses& t) {
  if (t.times.size() != t.poses.size()) throw Error("write_tum: " + std::to_string(t.times.size()) + " times for " +
                                                   std::to_string(t.poses.size()) + " poses", Error::Kind::Internal);
  AtomicFile f(path);
  auto& o = f.stream();
  o.precision(17);
  for (std::size_t i = 0; i < t.poses.size(); ++i) {
    o << t.times[i] << ' ';
    put_pose(o, t.poses[i]);
    o << '\n';
  }
  f.commit();
}

TimedPoses read_tum(const std::filesystem::path& path) {
  std::istringstream file(read_file(path));
  TimedPoses t;
  std::string text;
  std::size_t ln = 0;
  while (std::getline(file, text)) {
    ++ln;
    const auto first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos || text[first] == '#') continue;
    std::istringstream in(text);
    double v[8];
    std::string rest;
    if (!numbers(in, v, 8) || (in >> rest)) throw line_error(path, ln, "a TUM line is 8 numbers: time x y z qx qy qz qw");
    if (std::abs(Eigen::Vector4d(v[4], v[5], v[6], v[7]).norm() - 1.0) > 1e-3)
      throw line_error(path, ln, "the quaternion is not of unit length");
    t.times.push_back(v[0]);
    t.poses.push_back(pose_of(v + 1));
  }
  if (t.poses.empty()) throw file_error(path.string(), "no pose in the file");
  return t;
}

}  // namespace dsc
