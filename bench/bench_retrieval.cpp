// Retrieval over the paper's pool size (18 236 keys): index build and one top-1 query with
// nanoflann (KD-tree) and FAISS IndexFlatL2, at Scan Context's ring-key dimension (20) and
// DSC's descriptor dimension (256). Random keys (seeded); what time_retrieval() chooses from.
//   build-*/bench/bench_retrieval --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "dsc/eval/retrieval.hpp"

namespace {

constexpr std::size_t kPool = 18236;

std::vector<dsc::Descriptor> random_db(std::size_t dim) {
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.f, 1.f);
  std::vector<dsc::Descriptor> db(kPool);
  for (auto& d : db) {
    d.rows = 1;
    d.cols = static_cast<std::uint32_t>(dim);
    d.values.resize(dim);
    for (auto& v : d.values) v = n(rng);
    d.key = d.values;
  }
  return db;
}

class L2Method : public dsc::Method {
 public:
  std::string name() const override { return "l2"; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return {}; }
  double similarity(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    double s = 0;
    for (std::size_t i = 0; i < a.key.size(); ++i) s += (a.key[i] - b.key[i]) * (a.key[i] - b.key[i]);
    return -s;
  }
};

// One call = build + 10 queries; counters report the parts.
void BM_TimeRetrieval(benchmark::State& state) {
  const auto dim = static_cast<std::size_t>(state.range(0));
  const bool kdtree = state.range(1) != 0;
  const auto db = random_db(dim);
  std::vector<const dsc::Descriptor*> ptr;
  for (const auto& d : db) ptr.push_back(&d);
  L2Method m;
  dsc::eval::TimingConfig cfg;
  cfg.kdtree_max_dim = kdtree ? 1 << 20 : 0;
  dsc::eval::TimingResult r;
  for (auto _ : state) {
    r = dsc::eval::time_retrieval(m, ptr, cfg);
    benchmark::DoNotOptimize(r.answers.data());
  }
  state.counters["build_ms"] = r.build_s * 1e3;
  state.counters["query_ms"] = r.one_frame_ms;
  state.SetLabel(r.index);
}

}  // namespace

BENCHMARK(BM_TimeRetrieval)->Args({20, 1})->Args({20, 0})->Args({256, 1})->Args({256, 0})->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
