// Scale benchmark of the place database: single-query top-1 / top-10 time, build time and memory
// at 18 236 (the paper's KITTI pool), 100 k and 1 M stored 256-d keys, for
//   exact      dsc::Database (int8 bound pass + exact re-rank; exact answers)
//   eigen      plain float brute force, Eigen GEMV over row-major keys with precomputed norms
//   faiss-flat FAISS IndexFlatL2, one query at a time
//   faiss-ivf  dsc::ApproximateIndex (FAISS IVF-Flat), recall@1 against exact as a counter
// on two seeded synthetic sets: random unit vectors (the worst case for any pruning: distances
// concentrate) and clustered ones (200 unit centres + Gaussian noise, renormalised: like real
// descriptors, which cluster by place).
//
//   OPENBLAS_NUM_THREADS=1 build/bench/bench_database [--benchmark_filter=...]
//   DSC_BENCH_SIZES=18236,100000 build/bench/bench_database      (sizes to run; default all three)
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>
#include <faiss/IndexFlat.h>

#include "dsc/database.hpp"

namespace {

constexpr std::size_t kDim = 256;
constexpr std::size_t kQueries = 100;
constexpr std::size_t kCentres = 200;
constexpr float kNoise = 0.03f;  // per-dimension noise around a centre (noise norm ~0.48)

void normalise(float* v) {
  double n = 0;
  for (std::size_t j = 0; j < kDim; ++j) n += double(v[j]) * v[j];
  const auto inv = float(1.0 / std::sqrt(n));
  for (std::size_t j = 0; j < kDim; ++j) v[j] *= inv;
}

// n random unit vectors, or n points around kCentres centres; plus kQueries queries from the
// same distribution (never stored).
void generate(std::size_t n, bool clustered, std::uint64_t seed, std::vector<float>& keys,
              std::vector<float>& queries) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> centres(kCentres * kDim);
  for (std::size_t c = 0; c < kCentres; ++c) {
    for (std::size_t j = 0; j < kDim; ++j) centres[c * kDim + j] = g(rng);
    normalise(&centres[c * kDim]);
  }
  std::uniform_int_distribution<std::size_t> pick(0, kCentres - 1);
  auto fill = [&](float* v) {
    if (clustered) {
      const float* c = &centres[pick(rng) * kDim];
      for (std::size_t j = 0; j < kDim; ++j) v[j] = c[j] + kNoise * g(rng);
    } else {
      for (std::size_t j = 0; j < kDim; ++j) v[j] = g(rng);
    }
    normalise(v);
  };
  keys.resize(n * kDim);
  queries.resize(kQueries * kDim);
  for (std::size_t i = 0; i < n; ++i) fill(&keys[i * kDim]);
  for (std::size_t i = 0; i < kQueries; ++i) fill(&queries[i * kDim]);
}

// One data set and the structures built over it, built on first use; switching to another set
// frees the previous one (1 M x 256 floats is 1 GiB per copy).
struct Fixture {
  std::size_t n = 0;
  bool clustered = false;
  std::vector<float> keys, queries;
  std::unique_ptr<dsc::Database> db;
  double db_mib = 0;
  Eigen::VectorXf norms;
  std::unique_ptr<faiss::IndexFlatL2> flat;
  std::unique_ptr<dsc::ApproximateIndex> ivf;
  double ivf_recall = -1, ivf_build_s = 0;
  std::size_t nlist = 0;

  static Fixture& get(std::size_t n, bool clustered) {
    static std::unique_ptr<Fixture> f;
    if (!f || f->n != n || f->clustered != clustered) {
      f.reset();
      f = std::make_unique<Fixture>();
      f->n = n;
      f->clustered = clustered;
      generate(n, clustered, clustered ? 2 : 1, f->keys, f->queries);
    }
    return *f;
  }
  dsc::Database& database() {
    if (!db) {
      db = std::make_unique<dsc::Database>(kDim);
      for (std::size_t i = 0; i < n; ++i) db->add(&keys[i * kDim], std::int64_t(i), double(i) * 0.1);
      db_mib = double(db->memory_bytes()) / (1024.0 * 1024.0);
    }
    return *db;
  }
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<const RowMajor> X() const { return {keys.data(), Eigen::Index(n), Eigen::Index(kDim)}; }
  void eigen() {
    if (norms.size() == 0) norms = X().rowwise().squaredNorm();
  }
  faiss::IndexFlatL2& faiss_flat() {
    if (!flat) {
      flat = std::make_unique<faiss::IndexFlatL2>(faiss::Index::idx_t(kDim));
      flat->add(faiss::Index::idx_t(n), keys.data());
    }
    return *flat;
  }
  dsc::ApproximateIndex& approximate() {
    if (!ivf) {
      auto& d = database();
      dsc::ApproximateConfig cfg;
      cfg.nlist = n < 50000 ? 256 : 1024;
      cfg.nprobe = 16;
      nlist = cfg.nlist;
      const auto t0 = std::chrono::steady_clock::now();
      ivf = std::make_unique<dsc::ApproximateIndex>(d, cfg);
      ivf_build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::size_t hit = 0;
      for (std::size_t q = 0; q < kQueries; ++q) {
        const auto a = ivf->query(&queries[q * kDim], 1);
        const auto e = d.query(&queries[q * kDim], 1);
        hit += (!a.empty() && a[0].index == e[0].index);
      }
      ivf_recall = double(hit) / kQueries;
    }
    return *ivf;
  }
};

const char* set_name(bool clustered) { return clustered ? "clustered" : "random"; }

void bm_exact(benchmark::State& st, std::size_t n, bool clustered, std::size_t k) {
  auto& f = Fixture::get(n, clustered);
  auto& db = f.database();
  std::size_t q = 0, refined = 0, calls = 0;
  for (auto _ : st) {
    auto r = db.query(&f.queries[(q++ % kQueries) * kDim], k);
    benchmark::DoNotOptimize(r.data());
    refined += dsc::Database::query_stats().refined;
    ++calls;
  }
  st.counters["refined"] = double(refined) / double(calls);
  st.counters["MiB"] = f.db_mib;
  st.SetLabel(db.kernel_name());
}

void bm_eigen(benchmark::State& st, std::size_t n, bool clustered, std::size_t k) {
  auto& f = Fixture::get(n, clustered);
  f.eigen();
  std::size_t q = 0;
  Eigen::VectorXf d2 = Eigen::VectorXf::Zero(Eigen::Index(n));
  std::vector<std::pair<float, std::size_t>> top;
  for (auto _ : st) {
    const Eigen::Map<const Eigen::VectorXf> qv(&f.queries[(q++ % kQueries) * kDim], Eigen::Index(kDim));
    d2.noalias() = f.norms - 2.0f * (f.X() * qv);
    top.clear();
    for (std::size_t i = 0; i < n; ++i) {  // partial top-k
      const float v = d2[Eigen::Index(i)];
      if (top.size() < k) {
        top.push_back({v, i});
        std::push_heap(top.begin(), top.end());
      } else if (v < top.front().first) {
        std::pop_heap(top.begin(), top.end());
        top.back() = {v, i};
        std::push_heap(top.begin(), top.end());
      }
    }
    benchmark::DoNotOptimize(top.data());
  }
}

void bm_faiss_flat(benchmark::State& st, std::size_t n, bool clustered, std::size_t k) {
  auto& f = Fixture::get(n, clustered);
  auto& idx = f.faiss_flat();
  std::vector<float> d(k);
  std::vector<faiss::Index::idx_t> ids(k);
  std::size_t q = 0;
  for (auto _ : st) {
    idx.search(1, &f.queries[(q++ % kQueries) * kDim], faiss::Index::idx_t(k), d.data(), ids.data());
    benchmark::DoNotOptimize(ids.data());
  }
}

void bm_ivf(benchmark::State& st, std::size_t n, bool clustered, std::size_t k) {
  auto& f = Fixture::get(n, clustered);
  auto& idx = f.approximate();
  std::size_t q = 0;
  for (auto _ : st) {
    auto r = idx.query(&f.queries[(q++ % kQueries) * kDim], k);
    benchmark::DoNotOptimize(r.data());
  }
  st.counters["recall@1"] = f.ivf_recall;
  st.counters["build_s"] = f.ivf_build_s;
  st.SetLabel("nlist " + std::to_string(f.nlist) + " nprobe 16");
}

// Build: an empty database and n adds (what `dsc loop` does, one add per frame).
void bm_build(benchmark::State& st, std::size_t n, bool clustered) {
  auto& f = Fixture::get(n, clustered);
  for (auto _ : st) {
    dsc::Database db(kDim);
    for (std::size_t i = 0; i < n; ++i) db.add(&f.keys[i * kDim], std::int64_t(i), double(i) * 0.1);
    benchmark::DoNotOptimize(db.size());
  }
}

void bm_build_faiss_flat(benchmark::State& st, std::size_t n, bool clustered) {
  auto& f = Fixture::get(n, clustered);
  for (auto _ : st) {
    faiss::IndexFlatL2 idx{faiss::Index::idx_t(kDim)};
    idx.add(faiss::Index::idx_t(n), f.keys.data());
    benchmark::DoNotOptimize(idx.ntotal);
  }
}

std::vector<std::size_t> sizes() {
  std::vector<std::size_t> out;
  const char* env = std::getenv("DSC_BENCH_SIZES");
  std::stringstream ss(env ? env : "18236,100000,1000000");
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    if (!tok.empty()) out.push_back(std::stoul(tok));
  }
  return out;
}

}  // namespace

// On a shared, loaded machine the minimum over repetitions is the least disturbed figure; run
// with --benchmark_repetitions=N to get it next to mean and median.
double min_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

benchmark::internal::Benchmark* with_min(benchmark::internal::Benchmark* b) {
  return b->ComputeStatistics("min", min_of);
}

int main(int argc, char** argv) {
  omp_set_num_threads(1);  // single-query latency on one core, for every method alike
  for (std::size_t n : sizes()) {
    for (bool clustered : {false, true}) {
      const std::string tag = "/" + std::string(set_name(clustered)) + "/n:" + std::to_string(n);
      for (std::size_t k : {1u, 10u}) {
        const std::string kt = "/top" + std::to_string(k);
        with_min(benchmark::RegisterBenchmark(("exact" + tag + kt).c_str(), bm_exact, n, clustered, k)->Unit(benchmark::kMicrosecond));
        with_min(benchmark::RegisterBenchmark(("eigen" + tag + kt).c_str(), bm_eigen, n, clustered, k)->Unit(benchmark::kMicrosecond));
        with_min(benchmark::RegisterBenchmark(("faiss-flat" + tag + kt).c_str(), bm_faiss_flat, n, clustered, k)->Unit(benchmark::kMicrosecond));
        with_min(benchmark::RegisterBenchmark(("faiss-ivf" + tag + kt).c_str(), bm_ivf, n, clustered, k)->Unit(benchmark::kMicrosecond));
      }
      with_min(benchmark::RegisterBenchmark(("build-exact" + tag).c_str(), bm_build, n, clustered)->Unit(benchmark::kMillisecond));
      with_min(benchmark::RegisterBenchmark(("build-faiss-flat" + tag).c_str(), bm_build_faiss_flat, n, clustered)->Unit(benchmark::kMillisecond));
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
