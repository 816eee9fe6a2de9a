// Time per scan of each baseline's describe() on KITTI 00 frame 0 (124 668 points) and of one
// similarity() between frames 0 and 94 of KITTI 00 (a negative pair: every shift search runs in
// full). SSC needs labels: it runs on the labelled real reverse revisit of KITTI 08 (describe of
// 001500, 126 458 points; similarity 001500 vs 000720, the full two-step ICP).
// PointNetVLAD (full build): describe() of the same frame with the shipped model (ground removal,
// sampling to 4096 points and the torch-free fast path), the same with the LibTorch forward
// instead (pointnetvlad_describe_torch), and the time of one training tuple (P = 2, N = 6: 10
// scans forward + backward) for MLP output widths 128 .. 1024, the sizing rule of
// docs/baselines.md. SGPR (full build, the shipped model): describe() of the labelled 08/1500 (the
// semantic graph and its embedding) and one similarity() of 1500 against 720 (the tensor network
// and the head in both orders: what a query pays per candidate).
// Run single-threaded: build-*/bench/bench_baselines [--benchmark_filter=sc]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "dsc/baselines.hpp"
#include "dsc/io.hpp"
#include "../src/baselines/polar.hpp"  // internal: the reference arithmetic, for comparison
#ifdef DSC_BENCH_POINTNETVLAD
#include "dsc/pointnetvlad.hpp"
#include "../src/model/pointnetvlad_net.hpp"  // internal: the LibTorch network
#include "dsc/sgpr.hpp"
#include "dsc/overlapnet.hpp"
#endif

namespace {

const dsc::PointCloud& scan(int frame) {
  static std::map<int, dsc::PointCloud> cache;
  auto it = cache.find(frame);
  if (it == cache.end()) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.bin", frame);
    const std::filesystem::path p = std::filesystem::path(DSC_SHARED_DATA) / "kitti/sequences/00/velodyne" / name;
    it = cache.emplace(frame, dsc::io::read_kitti_bin(p)).first;
  }
  return it->second;
}

const dsc::PointCloud& labelled_08(const char* frame) {
  static std::map<std::string, dsc::PointCloud> cache;
  auto it = cache.find(frame);
  if (it == cache.end()) {
    const std::filesystem::path d = std::filesystem::path(DSC_SHARED_DATA) / "kitti/sequences/08";
    it = cache.emplace(frame, dsc::io::read_labelled_kitti_bin(d / "velodyne" / (std::string(frame) + ".bin"),
                                                               d / "labels" / (std::string(frame) + ".label")))
             .first;
  }
  return it->second;
}

void ssc_describe(benchmark::State& state) {
  const dsc::SemanticScanContext m;
  const auto& cloud = labelled_08("001500");
  for (auto _ : state) benchmark::DoNotOptimize(m.describe(cloud));
  state.counters["points"] = double(cloud.size());
}

void ssc_similarity(benchmark::State& state) {
  const dsc::SemanticScanContext m;
  const dsc::Descriptor a = m.describe(labelled_08("001500")), b = m.describe(labelled_08("000720"));
  for (auto _ : state) benchmark::DoNotOptimize(m.similarity(a, b));
}

void describe(benchmark::State& state, const char* method) {
  const auto m = dsc::make_baseline(method);
  const auto& cloud = scan(0);
  for (auto _ : state) benchmark::DoNotOptimize(m->describe(cloud));
  state.counters["points"] = double(cloud.size());
}

// Scan Context's image made the reference's way (per point: sqrt, atan in the quadrant rules,
// ceil in double), as a yardstick for describe/sc on the same machine and load.
void sc_reference_arithmetic(benchmark::State& state) {
  const auto& cloud = scan(0);
  const dsc::baselines_detail::PolarGrid grid(20, 60, 80.0);
  for (auto _ : state) {
    std::vector<float> image(1200, -1000.f);
    for (const auto& p : cloud.points) {
      const int bin = grid.exact_bin(p.x, p.y);
      if (bin >= 0 && image[bin] < p.z + 2.f) image[bin] = p.z + 2.f;
    }
    benchmark::DoNotOptimize(image.data());
  }
}

void similarity(benchmark::State& state, const char* method) {
  const auto m = dsc::make_baseline(method);
  const dsc::Descriptor a = m->describe(scan(0)), b = m->describe(scan(94));
  for (auto _ : state) benchmark::DoNotOptimize(m->similarity(a, b));
}

}  // namespace

BENCHMARK_CAPTURE(describe, sc, "sc")->Unit(benchmark::kMillisecond);
BENCHMARK(sc_reference_arithmetic)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(describe, isc, "isc")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(describe, m2dp, "m2dp")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(describe, iris, "iris")->Unit(benchmark::kMillisecond);
BENCHMARK(ssc_describe)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(similarity, sc, "sc")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(similarity, isc, "isc")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(similarity, m2dp, "m2dp")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(similarity, iris, "iris")->Unit(benchmark::kMicrosecond);
BENCHMARK(ssc_similarity)->Unit(benchmark::kMicrosecond);

#ifdef DSC_BENCH_POINTNETVLAD
// The shipped model (one thread), or none after SkipWithError.
std::optional<dsc::PointNetVladMethod> pointnetvlad_model(benchmark::State& state) {
  dsc::set_num_threads(1);
  const auto path = dsc::PointNetVladMethod::default_model_path();
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("no PointNetVLAD model");
    return std::nullopt;
  }
  return dsc::PointNetVladMethod::load(path);
}

void pointnetvlad_describe(benchmark::State& state) {
  const auto m = pointnetvlad_model(state);
  if (!m) return;
  const auto& cloud = scan(0);
  for (auto _ : state) benchmark::DoNotOptimize(m->describe(cloud));
  state.counters["points"] = double(cloud.size());
}

// describe() with the LibTorch forward of the same weights in place of the fast path.
void pointnetvlad_describe_torch(benchmark::State& state) {
  const auto m = pointnetvlad_model(state);
  if (!m) return;
  auto net = dsc::model::pointnetvlad_network(*m);
  const auto& cloud = scan(0);
  for (auto _ : state) {
    const auto input = dsc::pointnetvlad_input(cloud, m->config().input);
    benchmark::DoNotOptimize(dsc::model::torch_describe_inputs(*net, {input.data()}));
  }
}

void pointnetvlad_prepare(benchmark::State& state) {
  const auto& cloud = scan(0);
  for (auto _ : state) benchmark::DoNotOptimize(dsc::pointnetvlad_input(cloud));
}

// One tuple of 10 scans (random prepared inputs), forward + lazy-quadruplet-like loss + backward.
void pointnetvlad_train_tuple(benchmark::State& state) {
  dsc::set_num_threads(static_cast<int>(state.range(1)));
  dsc::PointNetVladConfig c;
  c.mlp_widths.back() = static_cast<int>(state.range(0));
  dsc::model::PnvNet net(c);
  auto x = torch::rand({10, 4096, 3}) * 2 - 1;
  for (auto _ : state) {
    auto d = net->forward(x);
    auto loss = (d.narrow(0, 0, 1) - d.narrow(0, 1, 9)).pow(2).sum();
    net->zero_grad();
    loss.backward();
  }
  state.counters["parameters"] = double(net->num_parameters());
}
// The shipped SGPR model, or none after SkipWithError.
std::optional<dsc::sgpr::SgprMethod> sgpr_model(benchmark::State& state) {
  const auto path = dsc::sgpr::SgprMethod::default_model_path();
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("no SGPR model");
    return std::nullopt;
  }
  return dsc::sgpr::SgprMethod::load(path);
}

void sgpr_describe(benchmark::State& state) {
  const auto m = sgpr_model(state);
  if (!m) return;
  const auto& cloud = labelled_08("001500");
  for (auto _ : state) benchmark::DoNotOptimize(m->describe(cloud));
  state.counters["nodes"] = double(m->describe(cloud).aux.at(0));
}

void sgpr_similarity(benchmark::State& state) {
  const auto m = sgpr_model(state);
  if (!m) return;
  const dsc::Descriptor a = m->describe(labelled_08("001500")), b = m->describe(labelled_08("000720"));
  for (auto _ : state) benchmark::DoNotOptimize(m->similarity(a, b));
}
// The shipped OverlapNet model, or none after SkipWithError.
std::optional<dsc::overlapnet::OverlapNetMethod> overlapnet_model(benchmark::State& state) {
  const auto path = dsc::overlapnet::OverlapNetMethod::default_model_path();
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("no OverlapNet model");
    return std::nullopt;
  }
  return dsc::overlapnet::OverlapNetMethod::load(path);
}

// Range image, normals and the leg on the real 08/1500.
void overlapnet_describe(benchmark::State& state) {
  const auto m = overlapnet_model(state);
  if (!m) return;
  const auto& cloud = labelled_08("001500");
  for (auto _ : state) benchmark::DoNotOptimize(m->describe(cloud));
}

// The delta head on one pair (08/1500 against 08/720), and the correlation head's yaw.
void overlapnet_similarity(benchmark::State& state) {
  const auto m = overlapnet_model(state);
  if (!m) return;
  const dsc::Descriptor a = m->describe(labelled_08("001500")), b = m->describe(labelled_08("000720"));
  for (auto _ : state) benchmark::DoNotOptimize(m->similarity(a, b));
}
void overlapnet_yaw(benchmark::State& state) {
  const auto m = overlapnet_model(state);
  if (!m) return;
  const dsc::Descriptor a = m->describe(labelled_08("001500")), b = m->describe(labelled_08("000720"));
  for (auto _ : state) benchmark::DoNotOptimize(m->relative_yaw(a, b));
}
BENCHMARK(overlapnet_describe)->Unit(benchmark::kMillisecond);
BENCHMARK(overlapnet_similarity)->Unit(benchmark::kMicrosecond);
BENCHMARK(overlapnet_yaw)->Unit(benchmark::kMicrosecond);
BENCHMARK(sgpr_describe)->Unit(benchmark::kMillisecond);
BENCHMARK(sgpr_similarity)->Unit(benchmark::kMicrosecond);
BENCHMARK(pointnetvlad_describe)->Unit(benchmark::kMillisecond);
BENCHMARK(pointnetvlad_describe_torch)->Unit(benchmark::kMillisecond);
BENCHMARK(pointnetvlad_prepare)->Unit(benchmark::kMillisecond);
BENCHMARK(pointnetvlad_train_tuple)->ArgsProduct({{128, 256, 1024}, {2}})->Unit(benchmark::kMillisecond)->Iterations(3);
#endif

BENCHMARK_MAIN();
