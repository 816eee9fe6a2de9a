#include "dsc/sim/demo_trajectory.hpp"

#include <cmath>
#include <vector>

#include "dsc/error.hpp"
#include "hash.hpp"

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

// A piece of a planar path: a straight line or a circular arc (turn = +1 left, -1 right).
struct Piece {
  Eigen::Vector2d start;
  double heading = 0;
  double length = 0;
  double radius = 0;  // 0: straight
  double turn = 0;
};

void at(const Piece& q, double s, Eigen::Vector2d* p, double* heading) {
  if (q.radius == 0) {
    *heading = q.heading;
    *p = q.start + s * Eigen::Vector2d(std::cos(q.heading), std::sin(q.heading));
    return;
  }
  const Eigen::Vector2d centre = q.start + q.turn * q.radius * Eigen::Vector2d(-std::sin(q.heading), std::cos(q.heading));
  *heading = q.heading + q.turn * s / q.radius;
  *p = centre + q.turn * q.radius * Eigen::Vector2d(std::sin(*heading), -std::cos(*heading));
}

// The rounded rectangle as pieces (counter-clockwise, starting in the middle of the bottom
// straight heading +x): half a straight, then corner, side, corner, ... and the other half.
std::vector<Piece> circuit_pieces(const DemoTrajectoryConfig& c) {
  const double a = c.length - 2 * c.corner_radius, b = c.width - 2 * c.corner_radius, r = c.corner_radius;
  const double arc = 0.5 * kPi * r;
  const double seg[9] = {a / 2, arc, b, arc, a, arc, b, arc, a / 2};
  std::vector<Piece> pieces;
  Eigen::Vector2d q(0.0, -c.width / 2);
  double h = 0.0;
  for (int k = 0; k < 9; ++k) {
    const bool is_arc = k % 2 == 1;
    pieces.push_back({q, h, seg[k], is_arc ? r : 0.0, is_arc ? 1.0 : 0.0});
    if (is_arc) {
      const Eigen::Vector2d centre = q + r * Eigen::Vector2d(-std::sin(h), std::cos(h));
      h += 0.5 * kPi;
      q = centre + r * Eigen::Vector2d(std::sin(h), -std::cos(h));
    } else {
      q += seg[k] * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
  }
  return pieces;
}

// Point and heading at arc length s of the closed circuit (any s: taken modulo its perimeter).
void circuit(const std::vector<Piece>& pieces, double s, Eigen::Vector2d* p, double* heading, bool* corner) {
  double perim = pieces.back().length;  // the closing half straight first, as the lap was measured
  for (std::size_t k = 0; k + 1 < pieces.size(); ++k) perim += pieces[k].length;
  s = std::fmod(s, perim);
  if (s < 0) s += perim;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    if (s <= pieces[k].length || k + 1 == pieces.size()) {
      *corner = pieces[k].radius > 0;
      at(pieces[k], s, p, heading);
      return;
    }
    s -= pieces[k].length;
  }
}

// A LiDAR pose (x forward, y left, z up) as KITTI's camera-0 pose: Tr L Tr^-1.
Eigen::Matrix4d camera_pose(const Eigen::Matrix4d& Tr, const Eigen::Matrix4d& Tr_inv, const Eigen::Matrix4d& lidar) {
  return Tr * lidar * Tr_inv;
}

// The LiDAR pose at ground position p (z up) with a heading about z and a pitch.
Eigen::Matrix4d lidar_pose(const Eigen::Vector2d& p, double z, double heading, double pitch) {
  Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
  L.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())).toRotationMatrix();
  L.topRightCorner<3, 1>() = Eigen::Vector3d(p.x(), p.y(), z);
  return L;
}

}  // namespace

Trajectory make_demo_trajectory(const DemoTrajectoryConfig& c) {
  if (c.length <= 2 * c.corner_radius || c.width <= 2 * c.corner_radius || c.speed <= 0 || c.rate <= 0)
    throw Error("demo trajectory: the circuit must be longer and wider than two corner radii, speed and rate > 0");
  const double a = c.length - 2 * c.corner_radius, b = c.width - 2 * c.corner_radius;
  const double perim = 2 * a + 2 * b + 2 * kPi * c.corner_radius;
  const double total = perim + c.revisit;
  const std::vector<Piece> pieces = circuit_pieces(c);
  Trajectory t;
  t.Tr = kitti_tr();
  const Eigen::Matrix4d Tr_inv = t.Tr.inverse();
  Eigen::Matrix4d first_inv = Eigen::Matrix4d::Identity();
  double s = 0.0, time = 0.0;
  for (std::size_t i = 0; s <= total; ++i) {
    Eigen::Vector2d p;
    double heading = 0;
    bool corner = false;
    circuit(pieces, s, &p, &heading, &corner);
    const double z = c.hill_height * 0.5 * (1.0 - std::cos(2 * kPi * std::fmod(s, perim) / perim));
    const double pitch = -std::atan(c.hill_height * kPi / perim * std::sin(2 * kPi * std::fmod(s, perim) / perim));
    const Eigen::Matrix4d L = lidar_pose(p, z, heading, pitch);
    if (i == 0) first_inv = L.inverse();
    t.camera_poses.push_back(camera_pose(t.Tr, Tr_inv, first_inv * L));
    t.times.push_back(time);
    const double v = c.speed + (corner ? -1.5 : 1.0) + 0.5 * std::sin(0.05 * s);
    s += v / c.rate;
    time += 1.0 / c.rate;
  }
  return t;
}

Trajectory make_city_trajectory(const CityTrajectoryConfig& c, std::uint64_t seed) {
  if (c.blocks_x < 1 || c.blocks_y < 1 || c.edges < 1 || !(c.block_min > 2 * c.corner_radius) ||
      !(c.block_max >= c.block_min) || !(c.corner_radius > 0) || !(c.speed > 1.5) || !(c.rate > 0) ||
      !(c.turn_probability >= 0 && c.turn_probability <= 1))
    throw Error("city trajectory: blocks and edges >= 1, block_min > 2 corner radii, block_max >= block_min, "
                "speed > 1.5 m/s, rate > 0, turn probability in [0, 1]");
  constexpr std::uint64_t kSalt = 0xC17D21FEull;
  std::uint64_t draw = 0;
  auto u = [&] { return detail::u01(seed, kSalt, draw++); };
  std::vector<double> xs{0.0}, ys{0.0};
  for (int i = 0; i < c.blocks_x; ++i) xs.push_back(xs.back() + c.block_min + (c.block_max - c.block_min) * u());
  for (int j = 0; j < c.blocks_y; ++j) ys.push_back(ys.back() + c.block_min + (c.block_max - c.block_min) * u());
  // The walk over junctions (i, j), direction one of +x, +y, -x, -y (0..3).
  const int di[4] = {1, 0, -1, 0}, dj[4] = {0, 1, 0, -1};
  int i = c.blocks_x / 2, j = c.blocks_y / 2, d = 0;
  auto inside = [&](int dir) {
    const int a = i + di[dir], b = j + dj[dir];
    return a >= 0 && a <= c.blocks_x && b >= 0 && b <= c.blocks_y;
  };
  std::vector<Eigen::Vector2d> nodes{{xs[static_cast<std::size_t>(i)], ys[static_cast<std::size_t>(j)]}};
  for (int e = 0; e < c.edges; ++e) {
    const int left = (d + 1) % 4, right = (d + 3) % 4;
    int next = -1;
    if (u() < c.turn_probability) {
      const bool prefer_left = u() < 0.5;
      const int first = prefer_left ? left : right, second = prefer_left ? right : left;
      next = inside(first) ? first : inside(second) ? second : -1;
    } else {
      (void)u();  // the same number of draws either way
    }
    if (next < 0) next = inside(d) ? d : inside(left) ? left : inside(right) ? right : -1;
    if (next < 0) throw Error("city trajectory: the walk is stuck (a grid of one junction?)");
    d = next;
    i += di[d];
    j += dj[d];
    nodes.emplace_back(xs[static_cast<std::size_t>(i)], ys[static_cast<std::size_t>(j)]);
  }
  // Straight lines between junctions, a quarter circle of corner_radius where the walk turns.
  std::vector<Piece> pieces;
  Eigen::Vector2d pos = nodes[0];
  auto line_to = [&](const Eigen::Vector2d& q) {
    const Eigen::Vector2d v = q - pos;
    if (v.norm() > 1e-9) pieces.push_back({pos, std::atan2(v.y(), v.x()), v.norm(), 0.0, 0.0});
    pos = q;
  };
  for (std::size_t k = 1; k + 1 < nodes.size(); ++k) {
    const Eigen::Vector2d a = (nodes[k] - nodes[k - 1]).normalized(), b = (nodes[k + 1] - nodes[k]).normalized();
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (std::abs(cross) < 0.5) continue;  // straight on through the junction
    line_to(nodes[k] - c.corner_radius * a);
    pieces.push_back({pos, std::atan2(a.y(), a.x()), 0.5 * kPi * c.corner_radius, c.corner_radius, cross > 0 ? 1.0 : -1.0});
    pos = nodes[k] + c.corner_radius * b;
  }
  line_to(nodes.back());

  Trajectory t;
  t.Tr = kitti_tr();
  const Eigen::Matrix4d Tr_inv = t.Tr.inverse();
  Eigen::Matrix4d first_inv = Eigen::Matrix4d::Identity();
  double time = 0.0, s_total = 0.0;
  std::size_t k = 0;
  double s = 0.0;  // within piece k
  for (std::size_t f = 0; k < pieces.size(); ++f) {
    Eigen::Vector2d p;
    double heading = 0;
    at(pieces[k], s, &p, &heading);
    const Eigen::Matrix4d L = lidar_pose(p, 0.0, heading, 0.0);
    if (f == 0) first_inv = L.inverse();
    t.camera_poses.push_back(camera_pose(t.Tr, Tr_inv, first_inv * L));
    t.times.push_back(time);
    const double v = c.speed + (pieces[k].radius > 0 ? -1.5 : 0.5) + 0.5 * std::sin(0.05 * s_total);
    s += v / c.rate;
    s_total += v / c.rate;
    time += 1.0 / c.rate;
    while (k < pieces.size() && s > pieces[k].length) {
      s -= pieces[k].length;
      ++k;
    }
  }
  return t;
}

}  // namespace dsc::sim
