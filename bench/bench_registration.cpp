// Loop verification speed and accuracy on simulated revisits: pairs of frames of the validation
// drive val-city (data/val-city, default simulator world) that are < 3 m apart and >= 30 s
// apart in time, registered query onto match from Scan Context's yaw (6-degree steps) as
// `dsc loop` does. One thread (OpenMP set to 1). Counters: ms/registration (CPU time of the one
// thread, so a loaded machine does not inflate it), accepted share and the median translation /
// rotation error against the simulator's ground truth.
//   build/bench/bench_registration [--benchmark_filter=...]   (DSC_BENCH_PAIRS=N, default 24)
// BM_Register starts from the prepared points (normals estimated in every call, as a single
// register_scans(Scan, Scan) does), BM_RegisterPrepared from scans made ready once
// (prepare_registration, what LoopClosure keeps), BM_RegisterFalse registers each query onto
// another pair's match (false candidates, with and without the coarse-stage bound). PCL's GICP (BM_PclGicp, -DDSC_BENCH_PCL=ON)
// runs on the same points with the same two stages; its final pose is judged by dsc's
// acceptance rule (fitness, RMSE, constraint and offset measured at that pose, no iteration).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <Eigen/Geometry>

#include "dsc/baselines.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/registration.hpp"

#ifdef DSC_HAVE_PCL
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#endif

namespace {

struct Pair {
  dsc::PointCloud query, match;
  Eigen::Matrix4d truth;  // query LiDAR in match LiDAR frame
  double yaw = 0;         // Scan Context's estimate of the same
};

const std::vector<Pair>& pairs() {
  static const std::vector<Pair> out = [] {
    omp_set_num_threads(1);
    const std::size_t want = std::getenv("DSC_BENCH_PAIRS") ? std::size_t(std::atoi(std::getenv("DSC_BENCH_PAIRS"))) : 24;
    const auto src = dsc::eval::open_simulated("val-city", {});
    const auto& tr = src.source->trajectory();
    std::vector<std::pair<std::size_t, std::size_t>> found;
    for (std::size_t j = 0; j < tr.size(); ++j) {
      double best = 3.0;
      std::size_t bi = j;
      for (std::size_t i = 0; i < j; ++i)
        if (tr.times[j] - tr.times[i] >= 30 && (tr.ground_xz(i) - tr.ground_xz(j)).norm() < best)
          best = (tr.ground_xz(i) - tr.ground_xz(j)).norm(), bi = i;
      if (bi != j) found.emplace_back(j, bi);
    }
    std::vector<Pair> p;
    const dsc::ScanContext sc;
    for (std::size_t k = 0; k < want && !found.empty(); ++k) {
      const auto [q, m] = found[k * found.size() / want];
      Pair x;
      x.query = src.source->frame(q);
      x.match = src.source->frame(m);
      x.truth = tr.lidar_pose(m).inverse() * tr.lidar_pose(q);
      x.yaw = -sc.relative_yaw(sc.describe(x.query), sc.describe(x.match)).value_or(0.0);
      p.push_back(std::move(x));
    }
    return p;
  }();
  return out;
}

std::pair<double, double> error(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  const Eigen::Matrix4d E = A.inverse() * B;
  return {E.topRightCorner<3, 1>().norm(),
          std::acos(std::clamp((E.topLeftCorner<3, 3>().trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI};
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void report(benchmark::State& state, std::size_t regs, std::size_t accepted, std::vector<double>& et,
            std::vector<double>& er) {
  state.counters["ms/registration"] =
      benchmark::Counter(double(regs), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["accepted"] = double(accepted) / double(std::max<std::size_t>(1, regs));
  state.counters["median_m"] = median(et);
  state.counters["median_deg"] = median(er);
}

// Every pair's query and match scans made ready for registration (outside the timing).
std::pair<std::vector<dsc::PreparedScan>, std::vector<dsc::PreparedScan>> prepared_pairs(const dsc::RegistrationConfig& cfg) {
  std::vector<dsc::PreparedScan> q, m;
  for (const auto& x : pairs()) {
    q.push_back(dsc::prepare_registration(dsc::prepare_scan(x.query, cfg), cfg));
    m.push_back(dsc::prepare_registration(dsc::prepare_scan(x.match, cfg), cfg));
  }
  return {q, m};
}

void BM_Prepare(benchmark::State& state) {
  const auto& p = pairs();
  std::size_t n = 0, points = 0;
  for (auto _ : state) {
    for (const auto& x : p) points += std::size_t(dsc::prepare_scan(x.query).cols());
    n += p.size();
  }
  state.counters["points"] = double(points) / double(std::max<std::size_t>(1, n));
  state.counters["ms/scan"] = benchmark::Counter(double(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Prepare)->Unit(benchmark::kMillisecond)->Iterations(2);

dsc::RegistrationConfig config_of(const benchmark::State& state) {
  dsc::RegistrationConfig cfg;
  cfg.algorithm = state.range(0) == 1 ? dsc::RegistrationConfig::Algorithm::PointToPlane
                                      : dsc::RegistrationConfig::Algorithm::GeneralizedIcp;
  if (state.range(1) == 0) cfg.min_coarse_fitness = 0.0;
  return cfg;
}

// Registers every pair's query onto its match (dsc::Scan or dsc::PreparedScan) and reports.
template <class S>
void register_pairs(benchmark::State& state, const dsc::RegistrationConfig& cfg, const std::vector<S>& q,
                    const std::vector<S>& m) {
  const auto& p = pairs();
  std::size_t regs = 0, accepted = 0;
  std::vector<double> et, er;
  for (auto _ : state) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      const auto r = dsc::register_scans(q[k], m[k], dsc::yaw_pose(p[k].yaw), cfg);
      accepted += r.accepted;
      const auto [t, a] = error(p[k].truth, r.pose);
      et.push_back(t);
      er.push_back(a);
    }
    regs += p.size();
  }
  report(state, regs, accepted, et, er);
}

// Args: 0 generalized ICP, 1 point-to-plane ICP (Open3D); then 1 with the coarse-stage bound
// (RegistrationConfig's default), 0 without.
void BM_Register(benchmark::State& state) {
  const auto cfg = config_of(state);
  std::vector<dsc::Scan> q, m;
  for (const auto& x : pairs()) q.push_back(dsc::prepare_scan(x.query, cfg)), m.push_back(dsc::prepare_scan(x.match, cfg));
  register_pairs(state, cfg, q, m);
}
BENCHMARK(BM_Register)->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMillisecond)->Iterations(2);

// The same on scans made ready once (normals outside the timing): what a cached scan costs.
void BM_RegisterPrepared(benchmark::State& state) {
  const auto cfg = config_of(state);
  const auto [q, m] = prepared_pairs(cfg);
  register_pairs(state, cfg, q, m);
}
BENCHMARK(BM_RegisterPrepared)->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMillisecond)->Iterations(2);

// False candidates: each pair's query onto another pair's match (half the pairs further on,
// another place of the drive), from the query's yaw, on prepared scans; with and without the
// coarse-stage bound. "accepted" should be 0.
void BM_RegisterFalse(benchmark::State& state) {
  const auto cfg = config_of(state);
  const auto& p = pairs();
  const auto [q, m] = prepared_pairs(cfg);
  std::size_t regs = 0, accepted = 0, coarse_rejected = 0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      const auto r = dsc::register_scans(q[k], m[(k + p.size() / 2) % p.size()], dsc::yaw_pose(p[k].yaw), cfg);
      accepted += r.accepted;
      coarse_rejected += r.coarse_rejected;
    }
    regs += p.size();
  }
  std::vector<double> none;
  report(state, regs, accepted, none, none);
  state.counters["coarse_rejected"] = double(coarse_rejected) / double(std::max<std::size_t>(1, regs));
}
BENCHMARK(BM_RegisterFalse)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// The whole verification of a candidate (dsc::verify_scans: the initial pose search, then ICP
// from its hypotheses) on prepared scans, as dsc loop runs it. Arg 0: true candidates (each pair's
// query onto its own match); 1: false ones (onto another pair's match, as BM_RegisterFalse);
// then 0: the defaults (the coarse stage on 2 m voxels), 1: a single-scale coarse stage
// (coarse_voxel_size 0).
// BM_Search is the initial pose search alone.
void BM_Verify(benchmark::State& state) {
  dsc::RegistrationConfig cfg;
  if (state.range(1) == 1) cfg.coarse_voxel_size = 0.0;
  const auto& p = pairs();
  const auto [q, m] = prepared_pairs(cfg);
  const std::size_t shift = state.range(0) == 1 ? p.size() / 2 : 0;
  std::size_t regs = 0, accepted = 0, icp = 0;
  std::vector<double> et, er;
  for (auto _ : state) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      const auto r = dsc::verify_scans(q[k], m[(k + shift) % p.size()], cfg);
      accepted += r.accepted;
      icp += std::size_t(r.hypotheses);
      if (shift == 0) {
        const auto [t, a] = error(p[k].truth, r.pose);
        et.push_back(t);
        er.push_back(a);
      }
    }
    regs += p.size();
  }
  report(state, regs, accepted, et, er);
  state.counters["icp_runs"] = double(icp) / double(std::max<std::size_t>(1, regs));
}
BENCHMARK(BM_Verify)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_Search(benchmark::State& state) {
  const dsc::RegistrationConfig cfg;
  const auto& p = pairs();
  const auto [q, m] = prepared_pairs(cfg);
  std::size_t n = 0;
  double score = 0.0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      const auto h = dsc::search_initial_poses(q[k], m[k], cfg);
      if (!h.empty()) score += h[0].score;
    }
    n += p.size();
  }
  state.counters["ms/search"] = benchmark::Counter(double(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["score"] = score / double(std::max<std::size_t>(1, n));
}
BENCHMARK(BM_Search)->Unit(benchmark::kMillisecond)->Iterations(2);

// Making one scan ready (normals, search grid, elevation span) from its prepared points.
void BM_PrepareRegistration(benchmark::State& state) {
  const dsc::RegistrationConfig cfg;
  std::vector<dsc::Scan> s;
  for (const auto& x : pairs()) s.push_back(dsc::prepare_scan(x.query, cfg));
  std::size_t n = 0;
  for (auto _ : state) {
    for (const auto& x : s) benchmark::DoNotOptimize(dsc::prepare_registration(x, cfg));
    n += s.size();
  }
  state.counters["ms/scan"] = benchmark::Counter(double(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PrepareRegistration)->Unit(benchmark::kMillisecond)->Iterations(2);

#ifdef DSC_HAVE_PCL
// PCL's GICP on the same prepared points, the same two stages (coarse 3 m, fine 1 m).
void BM_PclGicp(benchmark::State& state) {
  const auto& p = pairs();
  dsc::RegistrationConfig cfg;
  cfg.algorithm = dsc::RegistrationConfig::Algorithm::GeneralizedIcp;
  auto cloud = [](const dsc::Scan& s) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
    for (Eigen::Index i = 0; i < s.cols(); ++i) c->push_back({s(0, i), s(1, i), s(2, i)});
    return c;
  };
  std::vector<dsc::Scan> qs, ms;
  std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> q, m;
  for (const auto& x : p) {
    qs.push_back(dsc::prepare_scan(x.query, cfg));
    ms.push_back(dsc::prepare_scan(x.match, cfg));
    q.push_back(cloud(qs.back()));
    m.push_back(cloud(ms.back()));
  }
  std::vector<Eigen::Matrix4d> poses;
  std::size_t regs = 0;
  std::vector<double> et, er;
  for (auto _ : state) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      Eigen::Matrix4f T = dsc::yaw_pose(p[k].yaw).cast<float>();
      for (const auto& [dist, iters] : {std::pair{cfg.coarse_distance, cfg.coarse_iterations},
                                        std::pair{cfg.fine_distance, cfg.fine_iterations}}) {
        pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
        gicp.setCorrespondenceRandomness(cfg.neighbours);
        gicp.setMaxCorrespondenceDistance(dist);
        gicp.setMaximumIterations(iters);
        gicp.setTransformationEpsilon(1e-6);
        gicp.setInputSource(q[k]);
        gicp.setInputTarget(m[k]);
        pcl::PointCloud<pcl::PointXYZ> aligned;
        gicp.align(aligned, T);
        T = gicp.getFinalTransformation();
      }
      poses.push_back(T.cast<double>());
      const auto [t, a] = error(p[k].truth, poses.back());
      et.push_back(t);
      er.push_back(a);
    }
    regs += p.size();
  }
  // dsc's acceptance at PCL's pose (outside the timing): both stages with no iteration measure
  // fitness, RMSE and constraint there.
  dsc::RegistrationConfig judge = cfg;
  judge.algorithm = dsc::RegistrationConfig::Algorithm::GeneralizedIcp;
  judge.coarse_iterations = judge.fine_iterations = 0;
  judge.min_coarse_fitness = 0.0;
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < poses.size(); ++i)
    accepted += dsc::register_scans(qs[i % p.size()], ms[i % p.size()], poses[i], judge).accepted;
  report(state, regs, accepted, et, er);
}
BENCHMARK(BM_PclGicp)->Unit(benchmark::kMillisecond)->Iterations(2);
#endif

}  // namespace

BENCHMARK_MAIN();
