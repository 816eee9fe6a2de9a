#include "dsc/sim/demo_trajectory.hpp"

#include <cmath>

#include "dsc/error.hpp"

namespace dsc::sim {

Eigen::Matrix4d kitti_tr() {
  Eigen::Matrix4d Tr = Eigen::Matrix4d::Identity();
  Tr << 4.276802385584e-04, -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02,
      -7.210626507497e-03, 8.081198471645e-03, -9.999413164504e-01, -5.403984729748e-02,
      9.999738645903e-01, 4.859485810390e-04, -7.206933692422e-03, -2.921968648686e-01, 0, 0, 0, 1;
  return Tr;
}

namespace {
constexpr double kPi = 3.14159265358979323846;

// Point and heading at arc length s of the rounded rectangle (counter-clockwise, starting in the
// middle of the bottom straight heading +x).
void circuit(const DemoTrajectoryConfig& c, double s, Eigen::Vector2d* p, double* heading, bool* corner) {
  const double a = c.length - 2 * c.corner_radius, b = c.width - 2 * c.corner_radius, r = c.corner_radius;
  const double arc = 0.5 * kPi * r;
  const double seg[8] = {a / 2, arc, b, arc, a, arc, b, arc};
  double perim = a / 2;  // remaining half straight at the end
  for (double v : seg) perim += v;
  s = std::fmod(s, perim);
  if (s < 0) s += perim;
  // Start of each piece: position and heading.
  Eigen::Vector2d q(0.0, -c.width / 2);
  double h = 0.0;
  for (int k = 0; k < 9; ++k) {
    const bool is_arc = k < 8 && (k % 2 == 1);
    const double len = k < 8 ? seg[k] : a / 2;
    if (s <= len || k == 8) {
      *corner = is_arc;
      if (is_arc) {
        const Eigen::Vector2d centre = q + r * Eigen::Vector2d(-std::sin(h), std::cos(h));
        const double phi = s / r;
        *heading = h + phi;
        *p = centre + r * Eigen::Vector2d(std::sin(*heading), -std::cos(*heading));
      } else {
        *heading = h;
        *p = q + s * Eigen::Vector2d(std::cos(h), std::sin(h));
      }
      return;
    }
    s -= len;
    if (is_arc) {
      const Eigen::Vector2d centre = q + r * Eigen::Vector2d(-std::sin(h), std::cos(h));
      h += 0.5 * kPi;
      q = centre + r * Eigen::Vector2d(std::sin(h), -std::cos(h));
    } else {
      q += len * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
  }
}
}  // namespace

Trajectory make_demo_trajectory(const DemoTrajectoryConfig& c) {
  if (c.length <= 2 * c.corner_radius || c.width <= 2 * c.corner_radius || c.speed <= 0 || c.rate <= 0)
    throw Error("demo trajectory: the circuit must be longer and wider than two corner radii, speed and rate > 0");
  const double a = c.length - 2 * c.corner_radius, b = c.width - 2 * c.corner_radius;
  const double perim = 2 * a + 2 * b + 2 * kPi * c.corner_radius;
  const double total = perim + c.revisit;
  Trajectory t;
  t.Tr = kitti_tr();
  const Eigen::Matrix4d Tr_inv = t.Tr.inverse();
  Eigen::Matrix4d first_inv = Eigen::Matrix4d::Identity();
  double s = 0.0, time = 0.0;
  for (std::size_t i = 0; s <= total; ++i) {
    Eigen::Vector2d p;
    double heading = 0;
    bool corner = false;
    circuit(c, s, &p, &heading, &corner);
    const double z = c.hill_height * 0.5 * (1.0 - std::cos(2 * kPi * std::fmod(s, perim) / perim));
    const double pitch = -std::atan(c.hill_height * kPi / perim * std::sin(2 * kPi * std::fmod(s, perim) / perim));
    Eigen::Matrix4d L = Eigen::Matrix4d::Identity();  // LiDAR pose: x forward, y left, z up
    L.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())).toRotationMatrix();
    L.topRightCorner<3, 1>() = Eigen::Vector3d(p.x(), p.y(), z);
    if (i == 0) first_inv = L.inverse();
    L = first_inv * L;
    t.camera_poses.push_back(t.Tr * L * Tr_inv);
    t.times.push_back(time);
    const double v = c.speed + (corner ? -1.5 : 1.0) + 0.5 * std::sin(0.05 * s);
    s += v / c.rate;
    time += 1.0 / c.rate;
  }
  return t;
}

}  // namespace dsc::sim
