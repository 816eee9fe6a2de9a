#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/pose_graph.hpp"
#include "test_data.hpp"

namespace {

Eigen::Matrix4d pose(double x, double y, double z, double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() << x, y, z;
  return T;
}

// A 10 m square driven counter-clockwise, one pose a metre, back at the start: 41 poses.
std::vector<Eigen::Matrix4d> square() {
  std::vector<Eigen::Matrix4d> P{pose(0, 0, 0, 0)};
  const Eigen::Matrix4d step = pose(1, 0, 0, 0), turn = pose(0, 0, 0, M_PI / 2);
  for (int side = 0; side < 4; ++side)
    for (int i = 0; i < 10; ++i) P.push_back(P.back() * step * (i == 9 ? turn : Eigen::Matrix4d::Identity()));
  return P;
}

double max_position_error(const std::vector<Eigen::Matrix4d>& a, const std::vector<Eigen::Matrix4d>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).topRightCorner<3, 1>().norm());
  return m;
}

}  // namespace

// Odometry with a known drift (every step 1 degree too far left, 2 % too long) around the square
// ends 4.5 m from the start; one exact loop edge from vertex 0 to vertex 40 (the same place)
// pulls the optimised square back: the end meets the start, every pose within 0.35 m of the
// truth (from 4.5 m), and the ATE falls more than 5-fold.
TEST(PoseGraph, SquareLoopWithKnownDrift) {
  if (!dsc::pose_graph_optimizer_available()) GTEST_SKIP() << "optimising needs Ceres (DSC_WITH_CERES)";
  const auto truth = square();
  std::vector<Eigen::Matrix4d> odo{truth[0]};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    Eigen::Matrix4d D = truth[i - 1].inverse() * truth[i];
    D.topRightCorner<3, 1>() *= 1.02;
    odo.push_back(odo.back() * D * pose(0, 0, 0, M_PI / 180.0));
  }
  const double end_gap = (odo.back().topRightCorner<3, 1>() - odo.front().topRightCorner<3, 1>()).norm();
  EXPECT_GT(end_gap, 4.0);
  EXPECT_LT(end_gap, 5.0);
  dsc::PoseGraph g = dsc::odometry_graph(odo, dsc::odometry_information(0.05, 0.01));
  ASSERT_EQ(g.edges.size(), 40u);
  g.edges.push_back({0, 40, Eigen::Matrix4d::Identity(), dsc::odometry_information(0.01, 0.001), true});
  const double before = dsc::ate_rmse(odo, truth);
  const auto s = dsc::optimize_pose_graph(g);
  EXPECT_TRUE(s.converged);
  EXPECT_LT((g.poses.back().topRightCorner<3, 1>() - g.poses.front().topRightCorner<3, 1>()).norm(), 0.05);
  EXPECT_TRUE(g.poses[0].isApprox(odo[0]));  // vertex 0 is fixed
  EXPECT_LT(max_position_error(g.poses, truth), 0.35);
  const double after = dsc::ate_rmse(g.poses, truth);
  EXPECT_LT(after * 5, before) << before << " -> " << after;
}

// Exact odometry and a consistent loop: nothing moves.
TEST(PoseGraph, ConsistentGraphStays) {
  if (!dsc::pose_graph_optimizer_available()) GTEST_SKIP() << "optimising needs Ceres (DSC_WITH_CERES)";
  const auto truth = square();
  dsc::PoseGraph g = dsc::odometry_graph(truth, dsc::odometry_information(0.05, 0.01));
  g.edges.push_back({5, 35, truth[5].inverse() * truth[35], dsc::odometry_information(0.05, 0.01), true});
  dsc::optimize_pose_graph(g);
  EXPECT_LT(max_position_error(g.poses, truth), 1e-6);
}

// A loop's information is given in the query (second) vertex's frame, as registration gives it:
// the right perturbation [rho, phi] of the measured relative pose. Two edges join vertex 0 (fixed,
// at the origin) and vertex 1, both measured turned 90 degrees about z. Edge A is exact but sure
// only of x (and z) in vertex 1's frame; edge B is unsure and says vertex 1 stands at (1, 1, 0).
// Vertex 1's x axis is the world's y axis, so A pins world y at 0 and leaves world x to B: the
// optimum is (1, 0, 0). Read in the first vertex's frame, A would pin world x instead: (0, 1, 0).
TEST(PoseGraph, LoopInformationIsInTheSecondVertexFrame) {
  if (!dsc::pose_graph_optimizer_available()) GTEST_SKIP() << "optimising needs Ceres (DSC_WITH_CERES)";
  const Eigen::Matrix4d turned = pose(0, 0, 0, M_PI / 2);
  dsc::Information6 sure_of_x = dsc::Information6::Identity() * 1e6;
  sure_of_x(1, 1) = 1e-4;
  dsc::PoseGraph g;
  g.poses = {Eigen::Matrix4d::Identity(), pose(0.3, 0.4, 0.1, 1.4)};
  g.edges.push_back({0, 1, turned, sure_of_x, false});
  dsc::Information6 unsure = dsc::Information6::Identity();
  unsure.bottomRightCorner<3, 3>() *= 1e6;
  g.edges.push_back({0, 1, pose(1, 1, 0, M_PI / 2), unsure, false});
  dsc::optimize_pose_graph(g);
  EXPECT_NEAR(g.poses[1](0, 3), 1.0, 1e-3);
  EXPECT_NEAR(g.poses[1](1, 3), 0.0, 1e-3);
  EXPECT_NEAR(g.poses[1](2, 3), 0.0, 1e-3);

  // The same for rotation: A is sure of the turn about vertex 1's x axis (the world's y) and not
  // of the turn about its y axis; B says vertex 1 is tilted 0.05 rad about both. The optimum keeps
  // B's tilt about vertex 1's y axis only.
  dsc::Information6 sure_of_roll = dsc::Information6::Identity() * 1e6;
  sure_of_roll(4, 4) = 1e-4;
  Eigen::Matrix4d tilted = turned;
  tilted.topLeftCorner<3, 3>() *=
      Eigen::AngleAxisd(0.05 * std::sqrt(2.0), Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  dsc::Information6 unsure_rotation = dsc::Information6::Identity() * 1e6;
  unsure_rotation.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity();
  dsc::PoseGraph h;
  h.poses = {Eigen::Matrix4d::Identity(), turned};
  h.edges.push_back({0, 1, turned, sure_of_roll, false});
  h.edges.push_back({0, 1, tilted, unsure_rotation, false});
  dsc::optimize_pose_graph(h);
  const Eigen::AngleAxisd e(Eigen::Matrix3d(turned.topLeftCorner<3, 3>().transpose() * h.poses[1].topLeftCorner<3, 3>()));
  const Eigen::Vector3d phi = e.angle() * e.axis();
  EXPECT_NEAR(phi.x(), 0.0, 1e-3);
  EXPECT_NEAR(phi.y(), 0.05, 1e-3);
  EXPECT_NEAR(phi.z(), 0.0, 1e-3);
}

TEST(PoseGraph, BadEdgesAreErrors) {
  dsc::PoseGraph g = dsc::odometry_graph(square(), dsc::odometry_information(0.05, 0.01));
  g.edges.push_back({0, 99, Eigen::Matrix4d::Identity(), dsc::Information6::Identity(), true});
  EXPECT_THROW(dsc::optimize_pose_graph(g), dsc::Error);
  g.edges.back().to = 3;
  g.edges.back().information = -dsc::Information6::Identity();
  EXPECT_THROW(dsc::optimize_pose_graph(g), dsc::Error);
}

// The g2o writer read back: the same vertices, edges and information (17 digits).
TEST(PoseGraphFiles, G2oRoundTrip) {
  const auto dir = dsc::test::temp_dir("g2o");
  dsc::PoseGraph g = dsc::odometry_graph(square(), dsc::odometry_information(0.05, 0.01));
  dsc::Information6 info = dsc::Information6::Identity() * 3;
  info(0, 4) = info(4, 0) = 0.25;
  g.edges.push_back({2, 30, pose(0.3, -0.2, 0.01, 0.4), info, true});
  dsc::write_g2o(dir / "g.g2o", g);
  const auto r = dsc::read_g2o(dir / "g.g2o");
  ASSERT_EQ(r.poses.size(), g.poses.size());
  ASSERT_EQ(r.edges.size(), g.edges.size());
  for (std::size_t i = 0; i < g.poses.size(); ++i) EXPECT_TRUE(r.poses[i].isApprox(g.poses[i], 1e-12)) << i;
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    EXPECT_EQ(r.edges[i].from, g.edges[i].from);
    EXPECT_EQ(r.edges[i].to, g.edges[i].to);
    EXPECT_EQ(r.edges[i].loop, g.edges[i].loop);
    EXPECT_TRUE(r.edges[i].measurement.isApprox(g.edges[i].measurement, 1e-12));
    EXPECT_EQ(r.edges[i].information, g.edges[i].information);
  }
  // The loop edge's line: from, to, 7 pose values, 21 information values.
  std::ifstream in(dir / "g.g2o");
  std::string line, last;
  while (std::getline(in, line)) last = line;
  EXPECT_EQ(last.rfind("EDGE_SE3:QUAT 2 30 ", 0), 0u);
  std::istringstream ls(last);
  std::string tok;
  int count = 0;
  while (ls >> tok) ++count;
  EXPECT_EQ(count, 1 + 2 + 7 + 21);
  // g2o's units: rotation block x4, translation-rotation blocks x2 (i04 of 0.25 is 0.5, i33 12).
  std::vector<double> values;
  std::istringstream vs(last.substr(std::string("EDGE_SE3:QUAT 2 30 ").size()));
  for (double v; vs >> v;) values.push_back(v);
  ASSERT_EQ(values.size(), 7u + 21u);
  EXPECT_EQ(values[7 + 0], 3.0);   // i00
  EXPECT_EQ(values[7 + 4], 0.5);   // i04
  EXPECT_EQ(values[7 + 6], 3.0);   // i11
  EXPECT_EQ(values[7 + 15], 12.0);  // i33
  EXPECT_EQ(values[7 + 20], 12.0);  // i55
  std::ofstream(dir / "bad.g2o") << "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nEDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1\n";
  EXPECT_THROW(dsc::read_g2o(dir / "bad.g2o"), dsc::Error);
  std::filesystem::remove_all(dir);
}

// A hand-made g2o file in g2o's units: read back per radian (rotation block / 4, translation-
// rotation blocks / 2); FIX 0 is accepted, FIX of another vertex or of nothing is an error.
TEST(PoseGraphFiles, G2oReadsG2osUnitsAndFix) {
  const auto dir = dsc::test::temp_dir("g2o_units");
  const std::string vertices = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  // Upper triangle row by row: diagonal 1 2 3 4 8 12, (0,3) = 2, (3,5) = 4.
  const std::string edge = "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1  1 0 0 2 0 0  2 0 0 0 0  3 0 0 0  4 0 4  8 0  12\n";
  std::ofstream(dir / "g.g2o") << vertices << "FIX 0\n" << edge;
  const auto g = dsc::read_g2o(dir / "g.g2o");
  ASSERT_EQ(g.edges.size(), 1u);
  dsc::Information6 expected = dsc::Information6::Zero();
  expected.diagonal() << 1, 2, 3, 1, 2, 3;
  expected(0, 3) = expected(3, 0) = 1;
  expected(3, 5) = expected(5, 3) = 1;
  EXPECT_EQ(g.edges[0].information, expected);
  std::ofstream(dir / "other.g2o") << vertices << "FIX 1\n" << edge;
  EXPECT_THROW(dsc::read_g2o(dir / "other.g2o"), dsc::Error);
  std::ofstream(dir / "empty.g2o") << vertices << "FIX\n" << edge;
  EXPECT_THROW(dsc::read_g2o(dir / "empty.g2o"), dsc::Error);
  std::ofstream(dir / "junk.g2o") << vertices << "FIX 0 x\n" << edge;
  EXPECT_THROW(dsc::read_g2o(dir / "junk.g2o"), dsc::Error);
  std::filesystem::remove_all(dir);
}

// An independent reader (g2o_chi2.py: g2o's EDGE_SE3:QUAT error, translation and quaternion
// vector part with w >= 0 of Z^-1 X_from^-1 X_to) computes each edge's chi2 from the written file
// with the file's information. It equals the chi2 per radian, [rho, phi]' I [rho, phi], of the
// edge's known error exp([rho, phi]) to first order; and it equals, to rounding, the cost the
// library's optimiser starts from (Ceres' cost is half the sum of the chi2). The edges have
// translation-rotation information; edge 1 -> 2 turns by -4 rad (yaw 2 to -2), where the
// quaternion of T_from^-1 T_to and the measurement's fall in opposite hemispheres (w < 0 against
// w > 0). With the information as given per radian g2o's chi2 would be far off (checked below).
TEST(PoseGraphFiles, G2oChi2AsG2oReadsIt) {
#ifndef DSC_PYTHON3
  GTEST_SKIP() << "no python3 found at configure time";
#else
  const auto dir = dsc::test::temp_dir("g2o_chi2");
  const auto tilt = [](Eigen::Matrix4d T, double roll, double pitch) {
    T.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>() *
                              Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                              Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
    return T;
  };
  dsc::PoseGraph g;
  g.poses = {pose(0, 0, 0, 0), tilt(pose(4, 1, 0.2, 2.0), 0.02, -0.01), tilt(pose(8, 1.5, 0.3, -2.0), -0.01, 0.03),
             pose(2, -6, 0.1, 1.2)};
  dsc::Information6 info = dsc::Information6::Zero();
  info.diagonal() << 100, 100, 400, 1e4, 1e4, 2500;
  info(0, 4) = info(4, 0) = 600;
  info(1, 3) = info(3, 1) = -500;
  info(2, 5) = info(5, 2) = 300;
  struct Err {
    std::size_t from, to;
    Eigen::Vector3d rho, phi;
  };
  const std::vector<Err> errors = {{0, 1, {0.01, -0.02, 0.005}, {0.004, 0.006, -0.003}},
                                   {1, 2, {-0.015, 0.01, 0.004}, {-0.005, 0.003, 0.006}},
                                   {3, 2, {0.02, 0.01, -0.01}, {0.002, -0.007, 0.004}}};
  std::vector<double> chi2_radian, chi2_as_given;
  for (const Err& e : errors) {
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity();  // measured^-1 (T_from^-1 T_to)
    E.topLeftCorner<3, 3>() = Eigen::AngleAxisd(e.phi.norm(), e.phi.normalized()).toRotationMatrix();
    E.topRightCorner<3, 1>() = e.rho;
    const Eigen::Matrix4d measured = g.poses[e.from].inverse() * g.poses[e.to] * E.inverse();
    g.edges.push_back({e.from, e.to, measured, info, false});
    Eigen::Matrix<double, 6, 1> r;
    r << e.rho, e.phi;
    chi2_radian.push_back(r.dot(info * r));
    r.tail<3>() *= 0.5;  // g2o's error, about half the rotation vector, against the unscaled information
    chi2_as_given.push_back(r.dot(info * r));
  }
  dsc::write_g2o(dir / "g.g2o", g);
  const std::string cmd = std::string("'") + DSC_PYTHON3 + "' '" + DSC_SOURCE_DIR + "/tests/pose_graph/g2o_chi2.py' '" +
                          (dir / "g.g2o").string() + "' > '" + (dir / "chi2.txt").string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream out(dir / "chi2.txt");
  std::vector<std::size_t> fixed;
  std::vector<double> chi2_g2o;
  std::string tag;
  while (out >> tag) {
    if (tag == "FIX") {
      std::size_t id;
      out >> id;
      fixed.push_back(id);
    } else {
      ASSERT_EQ(tag, "EDGE");
      std::size_t a, b;
      double c;
      out >> a >> b >> c;
      ASSERT_EQ(a, errors[chi2_g2o.size()].from);
      ASSERT_EQ(b, errors[chi2_g2o.size()].to);
      chi2_g2o.push_back(c);
    }
  }
  EXPECT_EQ(fixed, std::vector<std::size_t>{0});
  ASSERT_EQ(chi2_g2o.size(), errors.size());
  double total = 0.0;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    EXPECT_NEAR(chi2_g2o[i], chi2_radian[i], 1e-4 * chi2_radian[i]) << "edge " << i;
    EXPECT_GT(std::abs(chi2_as_given[i] - chi2_radian[i]), 0.3 * chi2_radian[i]) << "edge " << i;
    total += chi2_g2o[i];
  }
  if (dsc::pose_graph_optimizer_available()) {
    dsc::PoseGraph h = g;
    dsc::PoseGraphConfig c;
    c.max_iterations = 0;
    const dsc::PoseGraphSummary s = dsc::optimize_pose_graph(h, c);
    EXPECT_NEAR(2.0 * s.initial_cost, total, 1e-9 * total);
  }
  std::filesystem::remove_all(dir);
#endif
}

TEST(PoseGraphFiles, TumRoundTrip) {
  const auto dir = dsc::test::temp_dir("tum");
  dsc::TimedPoses t;
  for (std::size_t i = 0; i < 20; ++i) {
    t.times.push_back(1e9 + 0.1 * double(i));
    t.poses.push_back(pose(double(i), 0.5 * double(i), 0.1, 0.3 * double(i)));
  }
  dsc::write_tum(dir / "t.txt", t);
  const auto r = dsc::read_tum(dir / "t.txt");
  ASSERT_EQ(r.poses.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_DOUBLE_EQ(r.times[i], t.times[i]);
    EXPECT_TRUE(r.poses[i].isApprox(t.poses[i], 1e-12));
  }
  std::ofstream(dir / "bad.txt") << "# comment\n0 1 2 3 0 0 0\n";
  EXPECT_THROW(dsc::read_tum(dir / "bad.txt"), dsc::Error);
  std::ofstream(dir / "nonunit.txt") << "0 1 2 3 0 0 0 2\n";
  EXPECT_THROW(dsc::read_tum(dir / "nonunit.txt"), dsc::Error);
  std::filesystem::remove_all(dir);
}

// Drift: deterministic per seed, exact with zero noise, and growing with distance.
TEST(Drift, SeededAndZeroNoiseIsExact) {
  const auto truth = square();
  EXPECT_EQ(dsc::simulate_drift(truth, {}, 3), dsc::simulate_drift(truth, {}, 3));
  EXPECT_NE(dsc::simulate_drift(truth, {}, 3), dsc::simulate_drift(truth, {}, 4));
  const auto exact = dsc::simulate_drift(truth, {0, 0, 0, 0, 0}, 3);
  EXPECT_LT(max_position_error(exact, truth), 1e-9);
  EXPECT_GT(max_position_error(dsc::simulate_drift(truth, {}, 3), truth), 0.0);
}

// ATE is invariant to a rigid motion of the estimate and exact on a known offset.
TEST(Drift, AteAlignsRigidly) {
  const auto truth = square();
  std::vector<Eigen::Matrix4d> moved, shifted = truth;
  for (const auto& P : truth) moved.push_back(pose(5, -3, 1, 0.7) * P);
  EXPECT_LT(dsc::ate_rmse(moved, truth), 1e-9);
  // Every other pose 0.1 m up, the rest 0.1 m down: the alignment cannot remove it.
  for (std::size_t i = 0; i < shifted.size(); ++i) shifted[i](2, 3) += (i % 2 ? 0.1 : -0.1) * (i < 40 ? 1 : 0);
  EXPECT_NEAR(dsc::ate_rmse(shifted, truth), 0.1, 0.003);
  EXPECT_THROW(dsc::ate_rmse(moved, {truth[0]}), dsc::Error);
}

// The ATE's horizontal and vertical parts: four corners of a 1 m square, the estimate a saddle
// 0.1 m up and down (orthogonal to every rigid motion's first order, so the alignment is the
// identity): vertical 0.1 m exactly, horizontal 0; then a turned and shifted copy of the saddle
// gives the same parts.
TEST(Drift, AtePartsHorizontalAndVertical) {
  std::vector<Eigen::Matrix4d> truth, saddle, moved;
  const double xy[4][2] = {{-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}};
  for (const auto& c : xy) {
    truth.push_back(pose(c[0], c[1], 0, 0));
    saddle.push_back(pose(c[0], c[1], 0.4 * c[0] * c[1], 0));
    moved.push_back(pose(2, 1, -1, 0.3) * saddle.back());
  }
  for (const auto& est : {saddle, moved}) {
    const dsc::AteParts p = dsc::ate_parts(est, truth);
    EXPECT_NEAR(p.vertical, 0.1, 1e-9);
    EXPECT_NEAR(p.horizontal, 0.0, 1e-9);
    EXPECT_NEAR(p.rmse, 0.1, 1e-9);
    EXPECT_DOUBLE_EQ(p.rmse, dsc::ate_rmse(est, truth));
  }
}

// The drift model's information: exact on a 2 m step and a standing one, and it whitens what
// simulate_drift draws: over 20 000 steps of a straight drive (no yaw bias), every component of
// the whitened step error has mean square 1 within 5 %.
TEST(Drift, InformationOfTheDriftModelWhitensItsSteps) {
  dsc::DriftConfig c;
  c.yaw_bias_sigma = 0;
  const dsc::Information6 I = dsc::drift_information(pose(2, 0, 0, 0.1), c);
  EXPECT_DOUBLE_EQ(I(0, 0), 1 / (0.02 * 0.02));
  EXPECT_DOUBLE_EQ(I(1, 1), 1 / (0.02 * 0.02));
  EXPECT_DOUBLE_EQ(I(2, 2), 1 / (0.004 * 0.004));
  EXPECT_DOUBLE_EQ(I(3, 3), 1 / (1e-4 * 1e-4));
  EXPECT_DOUBLE_EQ(I(5, 5), 1 / (3e-4 * 3e-4));
  EXPECT_EQ((I - dsc::Information6(I.diagonal().asDiagonal())).norm(), 0.0);
  EXPECT_DOUBLE_EQ(dsc::drift_information(Eigen::Matrix4d::Identity(), c)(2, 2), 1e6);  // 1 mm floor

  std::vector<Eigen::Matrix4d> truth;
  for (int i = 0; i <= 20000; ++i) truth.push_back(pose(1.5 * i, 0, 0, 0));
  const auto odo = dsc::simulate_drift(truth, c, 11);
  Eigen::Matrix<double, 6, 1> ms = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Matrix4d D = truth[i - 1].inverse() * truth[i], M = odo[i - 1].inverse() * odo[i];
    const Eigen::Matrix4d E = D.inverse() * M;  // the step's error, a right perturbation
    const Eigen::AngleAxisd r(Eigen::Matrix3d(E.topLeftCorner<3, 3>()));
    Eigen::Matrix<double, 6, 1> e;
    e << E.topRightCorner<3, 1>(), r.angle() * r.axis();
    const dsc::Information6 W = dsc::drift_information(M, c);
    ms += (W.diagonal().cwiseSqrt().cwiseProduct(e)).cwiseAbs2();
  }
  ms /= double(truth.size() - 1);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(ms(k), 1.0, 0.05) << "component " << k;
}
