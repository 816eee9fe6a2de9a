// Simulator speed: full HDL-64E revolutions (64 x 2083 rays) on KITTI 00's trajectory (or the
// demo drive where the shared data is absent), tiles built beforehand / included.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <thread>

#include "dsc/io.hpp"
#include "dsc/simulator.hpp"

namespace {

dsc::Trajectory bench_trajectory() {
  const std::filesystem::path dir = std::filesystem::path(DSC_SHARED_DATA) / "kitti/sequences/00";
  if (std::filesystem::exists(dir / "poses.txt")) return dsc::io::read_trajectory(dir);
  return dsc::sim::make_demo_trajectory();
}

const dsc::sim::SimulatedSequence& sequence() {
  static const auto seq = std::make_unique<dsc::sim::SimulatedSequence>(
      bench_trajectory(), dsc::sim::WorldConfig{}, dsc::sim::SensorConfig::hdl64e(), 1, "bench");
  return *seq;
}

// Frames 0..199 (about 170 m of driving), tiles warm after the first pass.
void BM_FrameWarm(benchmark::State& state) {
  const auto& seq = sequence();
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (std::size_t i = 0; i < 200; ++i) (void)seq.frame(i);  // warm the tile cache
  std::size_t frames = 0;
  for (auto _ : state) {
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (std::size_t i = t; i < 40; i += threads) benchmark::DoNotOptimize(seq.frame(i * 5).points.data());
      });
    for (auto& th : pool) th.join();
    frames += 40;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameWarm)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A fresh sequence each iteration: world generation + tile BVH builds included.
void BM_FrameCold(benchmark::State& state) {
  const auto threads = static_cast<std::size_t>(state.range(0));
  const dsc::Trajectory traj = bench_trajectory();
  std::size_t frames = 0;
  for (auto _ : state) {
    const dsc::sim::SimulatedSequence seq(traj, {}, dsc::sim::SensorConfig::hdl64e(), 1, "bench");
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (std::size_t i = t; i < 300; i += threads) benchmark::DoNotOptimize(seq.frame(i).points.data());
      });
    for (auto& th : pool) th.join();
    frames += 300;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameCold)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
BENCHMARK_MAIN();
