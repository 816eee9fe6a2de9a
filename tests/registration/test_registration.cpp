#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>
#include <omp.h>

#include "dsc/error.hpp"
#include "dsc/registration.hpp"
#include "synthetic_scene.hpp"

namespace {

using dsc::test::pose_xyz_yaw;

// Translation (m) and rotation (deg) of A^-1 B.
std::pair<double, double> error(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  const Eigen::Matrix4d E = A.inverse() * B;
  const double c = std::clamp((E.topLeftCorner<3, 3>().trace() - 1.0) / 2.0, -1.0, 1.0);
  return {E.topRightCorner<3, 1>().norm(), std::acos(c) * 180.0 / M_PI};
}

// A scan of scene 4 and the same points seen from a sensor turned by 15 degrees and shifted by
// (1.2, 0.7, 0) m (p_query = T^-1 p_match): a true loop whose pose is known exactly.
struct TurnedCopy {
  Eigen::Matrix3Xf match, query;
  Eigen::Matrix4d pose;  // query in match's frame
};
TurnedCopy turned_copy(const dsc::RegistrationConfig& cfg) {
  TurnedCopy t;
  t.pose = pose_xyz_yaw(1.2, 0.7, 0.0, 15.0 * M_PI / 180.0);
  t.match = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(4), Eigen::Matrix4d::Identity()), cfg);
  t.query = t.match;
  const Eigen::Matrix4f inv = t.pose.inverse().cast<float>();
  for (Eigen::Index i = 0; i < t.query.cols(); ++i)
    t.query.col(i) = inv.topLeftCorner<3, 3>() * t.match.col(i) + inv.topRightCorner<3, 1>();
  return t;
}

}  // namespace

// A scan and the same place seen from a sensor turned by 20 degrees and shifted by (1.6, -0.9,
// 0.05) m: registered from the 6-degree-step yaw a Scan Context would give (18 degrees), the
// recovered pose is the known one within 3 cm and 0.15 degrees, for both algorithms.
TEST(Registration, RecoversAKnownPose) {
  const auto world = dsc::test::scene_points(1);
  const Eigen::Matrix4d match_pose = pose_xyz_yaw(0, 0, 0, 0);
  const Eigen::Matrix4d query_pose = pose_xyz_yaw(1.6, -0.9, 0.05, 20.0 * M_PI / 180.0);
  const Eigen::Matrix4d truth = match_pose.inverse() * query_pose;  // query in match's frame
  for (auto alg : {dsc::RegistrationConfig::Algorithm::GeneralizedIcp, dsc::RegistrationConfig::Algorithm::PointToPlane}) {
    dsc::RegistrationConfig cfg;
    cfg.algorithm = alg;
    const auto q = dsc::prepare_scan(dsc::test::scan_from(world, query_pose, 0.01, 1), cfg);
    const auto m = dsc::prepare_scan(dsc::test::scan_from(world, match_pose, 0.01, 2), cfg);
    ASSERT_GT(q.cols(), 1000);
    const auto r = dsc::register_scans(q, m, dsc::yaw_pose(18.0 * M_PI / 180.0), cfg);
    const auto [et, er] = error(truth, r.pose);
    EXPECT_LT(et, 0.03) << "algorithm " << int(alg);
    EXPECT_LT(er, 0.15) << "algorithm " << int(alg);
    EXPECT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint;
    EXPECT_GT(r.fitness, 0.8);
    // The information is symmetric positive definite, in x y z / rotation order: translation
    // along the street (x) is the least constrained direction of the scene's walls.
    EXPECT_TRUE(r.information.isApprox(r.information.transpose()));
    using Solver = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>;
    EXPECT_GT(Solver(r.information).eigenvalues()(0), 0.0);
  }
}

// The offset max_offset bounds is the sensors': a loop registered well is rejected beyond it,
// accepted within it, at the same pose.
TEST(Registration, OffsetBeyondMaxOffsetIsRejected) {
  EXPECT_NEAR(dsc::sensor_offset(pose_xyz_yaw(-2.6, 1.0, 0, M_PI)), std::hypot(2.6, 1.0), 1e-12);
  const auto world = dsc::test::scene_points(1);
  const Eigen::Matrix4d truth = pose_xyz_yaw(-2.6, 0.0, 0.0, M_PI);  // query in match's frame
  dsc::RegistrationConfig cfg;
  const auto q = dsc::prepare_scan(dsc::test::scan_from(world, truth, 0.01, 1), cfg);
  const auto m = dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity(), 0.01, 2), cfg);
  const auto r = dsc::register_scans(q, m, truth, cfg);
  ASSERT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint;
  EXPECT_LT(error(truth, r.pose).first, 0.05);
  cfg.max_offset = 2.5;
  const auto c = dsc::register_scans(q, m, truth, cfg);
  EXPECT_TRUE(c.pose.isApprox(r.pose));  // the same alignment
  EXPECT_FALSE(c.accepted);
}

// The initial pose search finds a pose 8 m to the side and turned by 150 degrees within a grid
// cell and a yaw step, from no guess; verify_scans then recovers it within 5 cm and 0.2 degrees.
// Two different streets score lower than the true pose.
TEST(Registration, PoseSearchFindsAnOffsetTurnedPose) {
  const auto world = dsc::test::scene_points(1);
  const Eigen::Matrix4d truth = pose_xyz_yaw(1.5, 8.0, 0.0, 150.0 * M_PI / 180.0);
  const dsc::RegistrationConfig cfg;
  const auto q = dsc::prepare_registration(dsc::prepare_scan(dsc::test::scan_from(world, truth, 0.01, 1), cfg), cfg);
  const auto m = dsc::prepare_registration(
      dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity(), 0.01, 2), cfg), cfg);
  const auto h = dsc::search_initial_poses(q, m, cfg);
  ASSERT_FALSE(h.empty());
  ASSERT_LE(int(h.size()), cfg.search_hypotheses);
  const auto [et, er] = error(truth, h[0].pose);
  EXPECT_LT(et, 1.5 * cfg.search_cell);
  EXPECT_LT(er, cfg.search_yaw_step_deg);
  EXPECT_GT(h[0].score, 0.5);
  const auto r = dsc::verify_scans(q, m, cfg);
  ASSERT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint;
  EXPECT_LT(error(truth, r.pose).first, 0.05);
  EXPECT_LT(error(truth, r.pose).second, 0.2);
  EXPECT_EQ(r.search_score, h[0].score);
  const auto other = dsc::prepare_registration(
      dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(2), Eigen::Matrix4d::Identity(), 0.01, 2), cfg),
      cfg);
  const auto ho = dsc::search_initial_poses(q, other, cfg);
  ASSERT_FALSE(ho.empty());
  EXPECT_LT(ho[0].score, h[0].score);
  EXPECT_FALSE(dsc::verify_scans(q, other, cfg).accepted);
  // Cheap rejection: above the true pose's score, no ICP runs.
  dsc::RegistrationConfig strict = cfg;
  strict.min_search_score = h[0].score + 0.01;
  const auto s = dsc::verify_scans(q, m, strict);
  EXPECT_TRUE(s.search_rejected);
  EXPECT_FALSE(s.accepted);
  EXPECT_EQ(s.hypotheses, 0);
}

// Registering a scan onto itself from the identity gives the identity exactly (to float noise).
TEST(Registration, ItselfIsTheIdentity) {
  const auto s = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(3), Eigen::Matrix4d::Identity()));
  const auto r = dsc::register_scans(s, s, Eigen::Matrix4d::Identity());
  const auto [et, er] = error(Eigen::Matrix4d::Identity(), r.pose);
  EXPECT_LT(et, 1e-4);
  EXPECT_LT(er, 1e-3);
  EXPECT_DOUBLE_EQ(r.fitness, 1.0);
  EXPECT_TRUE(r.accepted);
}

// Two different streets (another seed: other setbacks, boxes, poles) from the same initial
// guess: ICP converges to something, but the fit is not a loop.
TEST(Registration, FalseCandidateRejected) {
  const auto a = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(1), Eigen::Matrix4d::Identity()));
  for (std::uint64_t seed : {2, 5, 9}) {
    const auto b = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(seed), Eigen::Matrix4d::Identity()));
    const auto r = dsc::register_scans(a, b, Eigen::Matrix4d::Identity());
    EXPECT_FALSE(r.accepted) << "seed " << seed << ": fitness " << r.fitness << " rmse " << r.rmse << " constraint "
                             << r.constraint;
  }
}

// The coarse-stage bound: two different streets end after the coarse stage (rejected, the fine
// stage not run: no constraint, no information), and with the bound off they are still rejected,
// after the fine stage. For both algorithms.
TEST(Registration, CoarseStageRejectsAFalseCandidate) {
  for (auto alg : {dsc::RegistrationConfig::Algorithm::GeneralizedIcp, dsc::RegistrationConfig::Algorithm::PointToPlane}) {
    dsc::RegistrationConfig cfg;
    cfg.algorithm = alg;
    ASSERT_GT(cfg.min_coarse_fitness, 0.0);  // on by default
    const auto a = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(1), Eigen::Matrix4d::Identity()), cfg);
    const auto b = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(2), Eigen::Matrix4d::Identity()), cfg);
    const auto r = dsc::register_scans(a, b, Eigen::Matrix4d::Identity(), cfg);
    EXPECT_TRUE(r.coarse_rejected) << "algorithm " << int(alg) << ": coarse fitness " << r.coarse_fitness;
    EXPECT_LT(r.coarse_fitness, cfg.min_coarse_fitness);
    EXPECT_FALSE(r.accepted);
    EXPECT_EQ(r.fitness, r.coarse_fitness);
    EXPECT_EQ(r.constraint, 0.0);
    EXPECT_TRUE(r.information.isZero());
    dsc::RegistrationConfig off = cfg;
    off.min_coarse_fitness = 0.0;
    const auto full = dsc::register_scans(a, b, Eigen::Matrix4d::Identity(), off);
    EXPECT_FALSE(full.coarse_rejected);
    EXPECT_FALSE(full.accepted);
    EXPECT_EQ(full.coarse_fitness, r.coarse_fitness);  // the same coarse stage
  }
}

// A true loop passes the coarse-stage bound: a scan against itself turned by 15 degrees and
// shifted by (1.2, 0.7, 0) m, from yaw 12 degrees: accepted at the known pose, and the result is
// that of a registration without the bound bit for bit. For both algorithms.
TEST(Registration, CoarseStageKeepsATrueLoop) {
  const auto world = dsc::test::scene_points(4);
  const Eigen::Matrix4d query_pose = pose_xyz_yaw(1.2, 0.7, 0.0, 15.0 * M_PI / 180.0);
  for (auto alg : {dsc::RegistrationConfig::Algorithm::GeneralizedIcp, dsc::RegistrationConfig::Algorithm::PointToPlane}) {
    dsc::RegistrationConfig cfg;
    cfg.algorithm = alg;
    const auto m = dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity()), cfg);
    Eigen::Matrix3Xf q = m;  // the same points seen from query_pose: p_query = T^-1 p_match
    const Eigen::Matrix4f inv = query_pose.inverse().cast<float>();
    for (Eigen::Index i = 0; i < q.cols(); ++i) q.col(i) = inv.topLeftCorner<3, 3>() * m.col(i) + inv.topRightCorner<3, 1>();
    const auto r = dsc::register_scans(q, m, dsc::yaw_pose(12.0 * M_PI / 180.0), cfg);
    EXPECT_FALSE(r.coarse_rejected) << "algorithm " << int(alg);
    EXPECT_GE(r.coarse_fitness, cfg.min_coarse_fitness);
    EXPECT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint;
    const auto [et, er] = error(query_pose, r.pose);
    EXPECT_LT(et, 0.01) << "algorithm " << int(alg);
    EXPECT_LT(er, 0.05) << "algorithm " << int(alg);
    dsc::RegistrationConfig off = cfg;
    off.min_coarse_fitness = 0.0;
    const auto full = dsc::register_scans(q, m, dsc::yaw_pose(12.0 * M_PI / 180.0), off);
    EXPECT_EQ(full.pose, r.pose);
    EXPECT_EQ(full.fitness, r.fitness);
    EXPECT_EQ(full.rmse, r.rmse);
    EXPECT_EQ(full.information, r.information);
  }
}

// The earlier checks (fitness at the initial pose, after the first coarse iterations): two
// different streets end at one of them, rejected, with the fitness measured there (the initial
// one equal to a registration's of no iteration); a true loop passes both and is accepted at the
// pose a registration without the checks finds. Off (the bounds 0), neither is measured.
TEST(Registration, EarlyChecksRejectAFalseCandidateAndKeepATrueLoop) {
  dsc::RegistrationConfig cfg;
  cfg.min_initial_fitness = 0.2;
  cfg.min_check_fitness = 0.6;
  ASSERT_LT(cfg.check_iterations, cfg.coarse_iterations);
  dsc::RegistrationConfig off = cfg;
  off.min_initial_fitness = off.min_check_fitness = 0.0;
  dsc::RegistrationConfig judge = off;  // no iteration: the fitness at the initial pose
  judge.coarse_iterations = judge.fine_iterations = 0;
  judge.min_coarse_fitness = 0.0;

  const auto a = dsc::prepare_registration(
      dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(1), Eigen::Matrix4d::Identity()), cfg), cfg);
  const auto b = dsc::prepare_registration(
      dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(2), Eigen::Matrix4d::Identity()), cfg), cfg);
  const Eigen::Matrix4d start = dsc::yaw_pose(0.1);
  const auto r = dsc::register_scans(a, b, start, cfg);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(r.coarse_rejected);
  EXPECT_TRUE(r.information.isZero());
  EXPECT_EQ(r.initial_fitness, dsc::register_scans(a, b, start, judge).coarse_fitness);
  if (r.check_fitness < 0.0) {  // ended at the initial pose
    EXPECT_LT(r.initial_fitness, cfg.min_initial_fitness);
    EXPECT_EQ(r.fitness, r.initial_fitness);
    EXPECT_EQ(r.pose, start);
  } else {
    EXPECT_GE(r.initial_fitness, cfg.min_initial_fitness);
    EXPECT_LT(r.check_fitness, cfg.min_check_fitness);
    EXPECT_EQ(r.fitness, r.check_fitness);
  }
  const auto r_off = dsc::register_scans(a, b, start, off);
  EXPECT_FALSE(r_off.accepted);
  EXPECT_EQ(r_off.initial_fitness, -1.0);
  EXPECT_EQ(r_off.check_fitness, -1.0);

  const auto [m, q, query_pose] = turned_copy(cfg);
  const auto t = dsc::register_scans(q, m, dsc::yaw_pose(12.0 * M_PI / 180.0), cfg);
  EXPECT_TRUE(t.accepted) << "fitness " << t.fitness << " initial " << t.initial_fitness << " check " << t.check_fitness;
  EXPECT_GE(t.initial_fitness, cfg.min_initial_fitness);
  EXPECT_GE(t.check_fitness, cfg.min_check_fitness);
  const auto t_off = dsc::register_scans(q, m, dsc::yaw_pose(12.0 * M_PI / 180.0), off);
  const auto [et, er] = error(t_off.pose, t.pose);
  EXPECT_LT(et, 1e-4);
  EXPECT_LT(er, 1e-3);
  EXPECT_NEAR(t.fitness, t_off.fitness, 1e-3);
}

// The multi-scale coarse stage (the query's points averaged per 2 m cube): a true loop is
// accepted at the pose the single-scale registration finds, two different streets are rejected,
// and scans prepared without the coarse points register as those prepared with them, bit for bit.
TEST(Registration, MultiScaleCoarseStage) {
  dsc::RegistrationConfig cfg;
  cfg.coarse_voxel_size = 2.0;
  dsc::RegistrationConfig single;
  single.coarse_voxel_size = 0.0;
  const auto [m, q, query_pose] = turned_copy(cfg);
  const auto qp = dsc::prepare_registration(q, cfg), mp = dsc::prepare_registration(m, cfg);
  const auto r = dsc::register_scans(qp, mp, dsc::yaw_pose(12.0 * M_PI / 180.0), cfg);
  EXPECT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint;
  const auto [et, er] = error(query_pose, r.pose);
  EXPECT_LT(et, 0.01);
  EXPECT_LT(er, 0.05);
  const auto s1 = dsc::register_scans(q, m, dsc::yaw_pose(12.0 * M_PI / 180.0), single);
  const auto [dt, dr] = error(s1.pose, r.pose);
  EXPECT_LT(dt, 0.005);
  EXPECT_LT(dr, 0.05);
  // Prepared without the coarse points (another configuration): the same result.
  const auto plain = dsc::register_scans(dsc::prepare_registration(q, single), dsc::prepare_registration(m, single),
                                         dsc::yaw_pose(12.0 * M_PI / 180.0), cfg);
  EXPECT_EQ(plain.pose, r.pose);
  EXPECT_EQ(plain.fitness, r.fitness);
  EXPECT_EQ(plain.information, r.information);

  const auto a = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(1), Eigen::Matrix4d::Identity()), cfg);
  for (std::uint64_t seed : {2, 5, 9}) {
    const auto b = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(seed), Eigen::Matrix4d::Identity()), cfg);
    EXPECT_FALSE(dsc::register_scans(a, b, Eigen::Matrix4d::Identity(), cfg).accepted) << "seed " << seed;
  }
}

// A plain corridor (ground + two parallel walls) is rejected even from the true pose: nothing
// fixes the translation along it (the weakest-direction constraint is ~0).
TEST(Registration, DegenerateCorridorRejected) {
  const auto world = dsc::test::scene_points(1, true);
  const auto a = dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity(), 0.01, 1));
  const auto b = dsc::prepare_scan(dsc::test::scan_from(world, pose_xyz_yaw(2, 0, 0, 0), 0.01, 2));
  const auto r = dsc::register_scans(a, b, pose_xyz_yaw(-2, 0, 0, 0));
  EXPECT_GT(r.fitness, 0.8);
  EXPECT_LT(r.constraint, 0.005);
  EXPECT_FALSE(r.accepted);
}

// Empty, tiny and NaN-carrying scans: rejected or dropped, never a crash.
TEST(Registration, EmptyAndBadScans) {
  dsc::PointCloud bad;
  bad.points.push_back({NAN, 0, 0, 0});
  bad.points.push_back({5, 5, 0, 0});
  const auto s = dsc::prepare_scan(bad);
  EXPECT_EQ(s.cols(), 1);
  const auto e = dsc::prepare_scan(dsc::PointCloud{});
  EXPECT_EQ(e.cols(), 0);
  const auto full = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(1), Eigen::Matrix4d::Identity()));
  EXPECT_FALSE(dsc::register_scans(e, full, Eigen::Matrix4d::Identity()).accepted);
  EXPECT_FALSE(dsc::register_scans(full, s, Eigen::Matrix4d::Identity()).accepted);
}

TEST(Registration, YawPose) {
  const Eigen::Matrix4d T = dsc::yaw_pose(M_PI / 2);
  EXPECT_NEAR((T.topLeftCorner<3, 3>() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
}

// A scan made ready once (prepare_registration) registers exactly as the plain scans do: the
// same pose, fitness, RMSE, constraint and information bit for bit, for both algorithms, and the
// prepared scans can be reused. The calling thread's OpenMP setting is restored after each call.
TEST(Registration, PreparedScansGiveTheSameResultBitForBit) {
  const auto world = dsc::test::scene_points(1);
  const Eigen::Matrix4d query_pose = pose_xyz_yaw(1.6, -0.9, 0.05, 20.0 * M_PI / 180.0);
  omp_set_num_threads(3);
  for (auto alg : {dsc::RegistrationConfig::Algorithm::GeneralizedIcp, dsc::RegistrationConfig::Algorithm::PointToPlane}) {
    dsc::RegistrationConfig cfg;
    cfg.algorithm = alg;
    const auto q = dsc::prepare_scan(dsc::test::scan_from(world, query_pose, 0.01, 1), cfg);
    const auto m = dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity(), 0.01, 2), cfg);
    const auto pq = dsc::prepare_registration(q, cfg), pm = dsc::prepare_registration(m, cfg);
    EXPECT_EQ(pq.size(), std::size_t(q.cols()));
    EXPECT_EQ(pq.neighbours(), cfg.neighbours);
    const auto a = dsc::register_scans(q, m, dsc::yaw_pose(0.3), cfg);
    for (int again = 0; again < 2; ++again) {
      const auto b = dsc::register_scans(pq, pm, dsc::yaw_pose(0.3), cfg);
      EXPECT_EQ(a.pose, b.pose) << "algorithm " << int(alg);
      EXPECT_EQ(a.fitness, b.fitness);
      EXPECT_EQ(a.rmse, b.rmse);
      EXPECT_EQ(a.constraint, b.constraint);
      EXPECT_EQ(a.information, b.information);
      EXPECT_EQ(a.accepted, b.accepted);
    }
    EXPECT_EQ(omp_get_max_threads(), 3);
  }
  omp_set_num_threads(1);
}

// Prepared scans: empty ones give a rejected result at the initial pose; scans prepared with
// another neighbour count than the configuration's are an error.
TEST(Registration, PreparedScanChecks) {
  const auto s = dsc::prepare_scan(dsc::test::scan_from(dsc::test::scene_points(3), Eigen::Matrix4d::Identity()));
  const auto p = dsc::prepare_registration(s);
  const dsc::PreparedScan none;
  EXPECT_TRUE(none.empty());
  const auto r = dsc::register_scans(none, p, dsc::yaw_pose(0.5));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.pose, dsc::yaw_pose(0.5));
  dsc::RegistrationConfig other;
  other.neighbours = 10;
  EXPECT_THROW(dsc::register_scans(p, p, Eigen::Matrix4d::Identity(), other), dsc::Error);
  EXPECT_TRUE(dsc::register_scans(dsc::prepare_registration(s, other), dsc::prepare_registration(s, other),
                                  Eigen::Matrix4d::Identity(), other)
                  .accepted);
}

// The global registration (FPFH + RANSAC) gives ICP a pose where the search gives none (here a
// search held to yaw 0 and no translation): the pose 8 m aside, turned 150 degrees, is
// recovered; without it the candidate is rejected. Seeded: the same result twice.
TEST(Registration, GlobalRegistrationWhereTheSearchFails) {
  const auto world = dsc::test::scene_points(1);
  const Eigen::Matrix4d truth = pose_xyz_yaw(1.5, 8.0, 0.0, 150.0 * M_PI / 180.0);
  dsc::RegistrationConfig cfg;
  cfg.search_window = 0.0;
  cfg.search_yaw_step_deg = 360.0;
  cfg.min_search_score = 0.0;
  const auto q = dsc::prepare_registration(dsc::prepare_scan(dsc::test::scan_from(world, truth, 0.01, 1), cfg), cfg);
  const auto m = dsc::prepare_registration(
      dsc::prepare_scan(dsc::test::scan_from(world, Eigen::Matrix4d::Identity(), 0.01, 2), cfg), cfg);
  EXPECT_FALSE(dsc::verify_scans(q, m, cfg).accepted);
  cfg.global_registration = true;
  const auto r = dsc::verify_scans(q, m, cfg);
  ASSERT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse;
  EXPECT_TRUE(r.global);
  EXPECT_LT(error(truth, r.pose).first, 0.05);
  EXPECT_LT(error(truth, r.pose).second, 0.2);
  EXPECT_TRUE(dsc::verify_scans(q, m, cfg).pose.isApprox(r.pose, 0.0));
}
