// Per-stage profile of one DSC describe with the shipped model (models/dsc-default.dscm, or
// $DSC_MODEL) on KITTI 00 frame 0 (124 668 points), one thread: binning and segmentation,
// moments / covariance / eigenvalues, node features, both kNN graphs, each EdgeConv layer, layout
// pooling and its Fourier readout, NetVLAD, FC and the yaw signature.
//
// BM_Stages runs describe's steps with a StageClock and reports each stage's mean CPU
// microseconds a describe as a counter ("us total": their sum; BM_DescribeShipped is the same
// steps through DscMethod::describe). BM_Binning / BM_Moments /
// BM_Knn / BM_Forward time single stages alone. Skipped without ../shared/data (or $DSC_SHARED_DATA).
//
//   taskset -c 1 build/bench/bench_describe_stages --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "dsc/dsc_method.hpp"
#include "dsc/features.hpp"
#include "dsc/io.hpp"
#include "fast_net.hpp"
#include "graph.hpp"
#include "method_impl.hpp"
#include "segment_stages.hpp"
#include "stage_clock.hpp"

namespace {

std::filesystem::path frame_path() {
  const char* env = std::getenv("DSC_SHARED_DATA");
  const std::filesystem::path root = env ? env : DSC_SHARED_DATA;
  return root / "kitti/sequences/00/velodyne/000000.bin";
}

std::filesystem::path model_path() {
  const char* env = std::getenv("DSC_MODEL");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(DSC_SOURCE_DIR) / "models/dsc-default.dscm";
}

struct Fixture {
  bool ok = false;
  dsc::PointCloud cloud;
  std::unique_ptr<dsc::DscMethod> method;
  dsc::SegmentFeatures features;
  dsc::model::GraphInput graph;
  std::vector<std::int32_t> codes;

  Fixture() {
    if (!std::filesystem::exists(frame_path()) || !std::filesystem::exists(model_path())) return;
    dsc::set_num_threads(1);
    cloud = dsc::io::read_kitti_bin(frame_path());
    method = std::make_unique<dsc::DscMethod>(dsc::DscMethod::load(model_path()));
    features = dsc::compute_segment_features(cloud, config().features);
    graph = dsc::model::build_graph(features, config());
    codes.resize(cloud.size());
    dsc::detail::segment_codes(cloud.points.data(), cloud.size(), config().features.segmentation, codes.data());
    ok = true;
  }
  const dsc::NetworkConfig& config() const { return method->config(); }
  const dsc::model::FastNet& net() const { return *method->impl()->fast; }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

bool skip(benchmark::State& state) {
  if (fixture().ok) return false;
  state.SkipWithError(("KITTI 00 frame 0 (" + frame_path().string() + ") or the model (" + model_path().string() +
                       ") absent: set DSC_SHARED_DATA / DSC_MODEL")
                          .c_str());
  return true;
}

// describe() as its stages, each timed. The same steps as DscMethod::describe_features with one
// heading and no canonical turn (the shipped model's).
void BM_Stages(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  const auto& cfg = f.config();
  std::vector<std::int32_t> codes(f.cloud.size());
  dsc::model::StageClock clock;
  for (auto _ : state) {
    clock.start();
    dsc::detail::segment_codes(f.cloud.points.data(), f.cloud.size(), cfg.features.segmentation, codes.data());
    clock.lap("binning");
    const auto features = dsc::detail::features_from_codes(f.cloud.points.data(), f.cloud.size(), codes.data(), cfg.features);
    clock.lap("moments + eigenvalues");
    const auto graph = dsc::model::build_graph(features, cfg, &clock);
    benchmark::DoNotOptimize(f.net().forward(graph, &clock));
    benchmark::DoNotOptimize(dsc::DscMethod::yaw_signature(features));
    clock.lap("yaw signature");
  }
  double total = 0;
  for (const auto& [name, ns] : clock.totals()) {
    state.counters[std::string("us ") + name] = ns / 1e3 / static_cast<double>(state.iterations());
    total += ns;
  }
  state.counters["us total"] = total / 1e3 / static_cast<double>(state.iterations());
}

void BM_DescribeShipped(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.method->describe(f.cloud));
}

void BM_Binning(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  std::vector<std::int32_t> codes(f.cloud.size());
  for (auto _ : state) {
    dsc::detail::segment_codes(f.cloud.points.data(), f.cloud.size(), f.config().features.segmentation, codes.data());
    benchmark::DoNotOptimize(codes.data());
  }
}

void BM_Moments(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        dsc::detail::features_from_codes(f.cloud.points.data(), f.cloud.size(), f.codes.data(), f.config().features));
}

// One kNN graph of the scan's nodes with the model's k (nanoflann): arg 0 Euclidean, 1 eigenvalue space.
void BM_Knn(benchmark::State& state) {
  if (skip(state)) return;
  const auto& g = fixture().graph;
  const auto& pts = state.range(0) == 0 ? g.euclidean : g.eigen;
  const int k = state.range(0) == 0 ? g.k_euclidean : g.k_eigen;
  for (auto _ : state) benchmark::DoNotOptimize(dsc::model::knn_graph(pts, g.num_nodes, k));
  state.counters["nodes"] = g.num_nodes;
}

void BM_Forward(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.net().forward(f.graph));
}

}  // namespace

BENCHMARK(BM_Stages)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DescribeShipped)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Binning)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Moments)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Knn)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1);
BENCHMARK(BM_Forward)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
