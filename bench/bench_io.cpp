// Reader speed on the real files of ../shared/data (skipped where absent), page cache warm.
//   build/bench/bench_io
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "dsc/descriptor_file.hpp"
#include "dsc/io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path data(const std::string& rel) { return fs::path(DSC_SHARED_DATA) / rel; }

template <typename Fn>
void run(benchmark::State& state, const fs::path& path, Fn&& fn) {
  if (!fs::exists(path)) {
    state.SkipWithError("shared data absent");
    return;
  }
  std::size_t n = 0;
  for (auto _ : state) {
    auto r = fn(path);
    n = r.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["items"] = static_cast<double>(n);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(fs::file_size(path)));
}

void BM_read_kitti_bin(benchmark::State& s) {
  run(s, data("kitti/sequences/00/velodyne/000000.bin"), [](const fs::path& p) { return dsc::io::read_kitti_bin(p); });
}
void BM_read_pcd_binary(benchmark::State& s) {
  run(s, data("other_sensors/vlp16_lidar_iris/16line.pcd"), [](const fs::path& p) { return dsc::io::read_pcd(p); });
}
void BM_read_pcd_ascii(benchmark::State& s) {
  run(s, data("other_sensors/vlp16_lidar_iris/64line.pcd"), [](const fs::path& p) { return dsc::io::read_pcd(p); });
}
void BM_read_nclt_bin(benchmark::State& s) {
  run(s, data("other_sensors/nclt/1326652795280148.bin"), [](const fs::path& p) { return dsc::io::read_nclt_bin(p); });
}
void BM_read_poses(benchmark::State& s) {
  run(s, data("kitti/sequences/00/poses.txt"), [](const fs::path& p) { return dsc::io::read_poses(p); });
}

void BM_descriptor_file_roundtrip(benchmark::State& state) {
  // 4541 descriptors of 1 x 256 (a DSC describe of KITTI 00): write + read.
  dsc::io::DescriptorFile f;
  f.method = "dsc";
  f.rows = 1;
  f.cols = 256;
  for (std::uint64_t k = 0; k < 4541; ++k) f.frames.push_back(k);
  f.values.assign(f.frames.size() * 256, 0.5f);
  const fs::path path = fs::temp_directory_path() / "dsc_bench_io.dscd";
  for (auto _ : state) {
    dsc::io::write_descriptor_file(path, f);
    auto g = dsc::io::read_descriptor_file(path);
    benchmark::DoNotOptimize(g);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 2 * static_cast<std::int64_t>(fs::file_size(path)));
  fs::remove(path);
}

}  // namespace

BENCHMARK(BM_read_kitti_bin)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_read_pcd_binary)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_read_pcd_ascii)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_nclt_bin)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_read_poses)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_descriptor_file_roundtrip)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
