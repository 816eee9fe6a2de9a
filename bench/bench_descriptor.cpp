// Per-stage cost of one DSC descriptor on KITTI 00 frame 0 (124 668 points):
// read, segment, features, kNN graphs, network forward (fast path, and the torch path for
// reference, with and without tune_malloc_for_tensors()), whole describe(), and describe() for
// other k. ->Threads(2) runs two calls concurrently (throughput); the torch forward is also
// measured with 2 intra-op threads.
//
//   build/bench/bench_descriptor --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include <benchmark/benchmark.h>

#include "dsc/dsc_method.hpp"
#include "dsc/features.hpp"
#include "dsc/io.hpp"
#include "dsc/segmentation.hpp"
#include "fast_net.hpp"
#include "graph.hpp"
#include "method_impl.hpp"
#include "network.hpp"

namespace {

std::filesystem::path frame_path() {
  const char* env = std::getenv("DSC_SHARED_DATA");
  const std::filesystem::path root = env ? env : DSC_SHARED_DATA;
  return root / "kitti/sequences/00/velodyne/000000.bin";
}

struct Fixture {
  bool ok = false;
  dsc::PointCloud cloud;
  dsc::NetworkConfig config;
  dsc::SegmentFeatures features;
  dsc::model::GraphInput graph;
  std::unique_ptr<dsc::DscMethod> method;
  mutable dsc::model::DscNet net{nullptr};

  Fixture() {
    if (!std::filesystem::exists(frame_path())) return;
    dsc::set_num_threads(1);
    cloud = dsc::io::read_kitti_bin(frame_path());
    features = dsc::compute_segment_features(cloud, config.features);
    graph = dsc::model::build_graph(features, config);
    net = dsc::model::DscNet(config);
    net->reset_parameters(1);
    method = std::make_unique<dsc::DscMethod>(dsc::model::make_method(*net));
    ok = true;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

bool skip(benchmark::State& state) {
  if (fixture().ok) return false;
  state.SkipWithError(("KITTI 00 frame 0 absent (" + frame_path().string() + "): set DSC_SHARED_DATA").c_str());
  return true;
}

void BM_Read(benchmark::State& state) {
  if (skip(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(dsc::io::read_kitti_bin(frame_path()));
}

void BM_Segment(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(dsc::segment_indices(f.cloud, f.config.features.segmentation));
}

void BM_Features(benchmark::State& state) {  // segmentation included (one pass)
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(dsc::compute_segment_features(f.cloud, f.config.features));
  state.counters["valid_segments"] = f.features.num_valid();
}

void BM_Graph(benchmark::State& state) {  // node features + both kNN graphs
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(dsc::model::build_graph(f.features, f.config));
}

void BM_ForwardFast(benchmark::State& state) {
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.method->impl()->fast->forward(f.graph));
}

void BM_ForwardTorch(benchmark::State& state) {  // the training path, batch 1, no grad
  if (skip(state)) return;
  const auto& f = fixture();
  dsc::set_num_threads(static_cast<int>(state.range(0)));
  if (state.range(1)) dsc::tune_malloc_for_tensors();  // process-wide from here on
  const auto batch = dsc::model::collate(std::vector<dsc::model::GraphInput>{f.graph});
  c10::InferenceMode guard;
  for (auto _ : state) benchmark::DoNotOptimize(f.net->forward(batch));
  dsc::set_num_threads(1);
}

void BM_Describe(benchmark::State& state) {  // the whole descriptor from the point cloud
  if (skip(state)) return;
  const auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.method->describe(f.cloud));
}

// One kNN graph (k = 12) of the scan's nodes: arg 0 Euclidean, 1 eigenvalue space.
void BM_Knn(benchmark::State& state) {
  if (skip(state)) return;
  const auto& g = fixture().graph;
  const auto& pts = state.range(0) == 0 ? g.euclidean : g.eigen;
  for (auto _ : state) benchmark::DoNotOptimize(dsc::model::knn_graph(pts, g.num_nodes, 12));
}

// The whole descriptor for other k (both graphs): what the choice of k costs.
void BM_DescribeK(benchmark::State& state) {
  if (skip(state)) return;
  dsc::NetworkConfig c;
  c.k_euclidean = c.k_eigen = static_cast<int>(state.range(0));
  const auto m = dsc::DscMethod::random_init(1, c);
  for (auto _ : state) benchmark::DoNotOptimize(m.describe(fixture().cloud));
}

// The whole descriptor without (0) and with layout pooling, 8 x 6 cells x 16 (1), 16 x 10 x 8
// (2) or 24 x 12 x 8 (3), and the 24 x 12 x 8 grid with the segment height input (4: the shipped
// model's configuration): what the extra head and input cost.
void BM_DescribeLayout(benchmark::State& state) {
  if (skip(state)) return;
  struct Grid {
    int sectors, rings, width;
    float max_height_unit;
  };
  constexpr Grid kGrids[] = {{0, 0, 16, 0.f}, {8, 6, 16, 0.f}, {16, 10, 8, 0.f}, {24, 12, 8, 0.f},
                             {24, 12, 8, 4.f}};  // off, Q, R, S, U
  const Grid& grid = kGrids[state.range(0)];
  dsc::NetworkConfig c;
  c.layout_sectors = grid.sectors;
  c.layout_rings = grid.rings;
  c.layout_width = grid.width;
  c.max_height_unit = grid.max_height_unit;
  const auto m = dsc::DscMethod::random_init(1, c);
  for (auto _ : state) benchmark::DoNotOptimize(m.describe(fixture().cloud));
}

// The whole descriptor with the shipped model, models/dsc-default.dscm (polar frame + capped height
// + 24 x 12 x 8 layout read out as Fourier magnitudes): arg 0 as shipped, 1 with the canonical
// turn (dsc-canon).
void BM_DescribeShipped(benchmark::State& state) {
  if (skip(state)) return;
  const char* env = std::getenv("DSC_MODEL");  // another model file to time
  const auto path = env && *env ? std::filesystem::path(env) : std::filesystem::path(DSC_SOURCE_DIR) / "models/dsc-default.dscm";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("models/dsc-default.dscm absent");
    return;
  }
  const auto m = dsc::DscMethod::load(path).with_canonical_heading(state.range(0) == 1);
  for (auto _ : state) benchmark::DoNotOptimize(m.describe(fixture().cloud));
}

// The whole descriptor with N yaw hypotheses (dsc-yawN: one segmentation and graph, N forwards).
void BM_DescribeYawHypotheses(benchmark::State& state) {
  if (skip(state)) return;
  const auto m = fixture().method->with_yaw_hypotheses(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(m.describe(fixture().cloud));
}

}  // namespace

// Args: intra-op threads, tune_malloc_for_tensors() called. Registered first: the untuned case
// is only meaningful before anything has raised glibc's dynamic mmap threshold.
BENCHMARK(BM_ForwardTorch)->Unit(benchmark::kMillisecond)->Args({1, 0})->Args({1, 1})->Args({2, 1})->UseRealTime();
BENCHMARK(BM_Read)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Segment)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Features)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Graph)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Knn)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1);
BENCHMARK(BM_ForwardFast)->Unit(benchmark::kMillisecond)->Threads(1)->Threads(2)->UseRealTime();
BENCHMARK(BM_Describe)->Unit(benchmark::kMillisecond)->Threads(1)->Threads(2)->UseRealTime();
BENCHMARK(BM_DescribeK)->Unit(benchmark::kMillisecond)->Arg(8)->Arg(12)->Arg(16)->Arg(20);
BENCHMARK(BM_DescribeYawHypotheses)->Unit(benchmark::kMillisecond)->Arg(1)->Arg(2)->Arg(8)->Arg(12);
BENCHMARK(BM_DescribeShipped)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1);
BENCHMARK(BM_DescribeLayout)->Unit(benchmark::kMillisecond)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4);

BENCHMARK_MAIN();
