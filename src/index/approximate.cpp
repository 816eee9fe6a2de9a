// ApproximateIndex: FAISS IVF-Flat over a Database's keys, for maps too large for an exact scan
// (past ~1 M frames). The exclusion window is a FAISS IDSelector, so it is honoured exactly
// (excluded frames are never returned); only the set of visited cells is approximate.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <faiss/IndexFlat.h>
#include <faiss/IndexIVFFlat.h>
#include <faiss/impl/IDSelector.h>

#include "dsc/database.hpp"
#include "dsc/error.hpp"

namespace dsc {

namespace {
// Entry i is a candidate iff its time is <= tlim.
struct TimeSelector : faiss::IDSelector {
  TimeSelector(const Database& d, double t) : db(d), tlim(t) {}
  bool is_member(idx_t id) const override { return db.time(static_cast<std::size_t>(id)) <= tlim; }
  const Database& db;
  double tlim;
};
}  // namespace

struct ApproximateIndex::Impl {
  const Database& db;
  ApproximateConfig config;
  std::unique_ptr<faiss::IndexFlatL2> coarse;
  std::unique_ptr<faiss::IndexIVFFlat> ivf;
  std::size_t synced = 0;

  Impl(const Database& d, ApproximateConfig c) : db(d), config(c) {}
};

ApproximateIndex::ApproximateIndex(const Database& db, ApproximateConfig config)
    : impl_(std::make_unique<Impl>(db, config)) {
  const std::size_t n = db.size(), dim = db.dim();
  if (n == 0) throw Error("approximate index: the database is empty (nothing to train on)", Error::Kind::BadInput);
  const std::size_t nlist = std::clamp<std::size_t>(config.nlist, 1, n);
  const auto d = static_cast<faiss::Index::idx_t>(dim);
  impl_->coarse = std::make_unique<faiss::IndexFlatL2>(d);
  impl_->ivf = std::make_unique<faiss::IndexIVFFlat>(impl_->coarse.get(), d, nlist, faiss::METRIC_L2);
  impl_->ivf->cp.seed = static_cast<int>(config.seed & 0x7fffffff);
  // A seeded sample of the keys for k-means.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(config.seed);
  const std::size_t ns = std::min(n, std::max(config.train_size, nlist));
  for (std::size_t i = 0; i < ns; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, n - 1);
    std::swap(order[i], order[pick(rng)]);
  }
  std::vector<float> sample(ns * dim);
  for (std::size_t i = 0; i < ns; ++i) std::copy(db.key(order[i]), db.key(order[i]) + dim, sample.begin() + static_cast<std::ptrdiff_t>(i * dim));
  impl_->ivf->train(static_cast<faiss::Index::idx_t>(ns), sample.data());
  sync();
}

ApproximateIndex::~ApproximateIndex() = default;

void ApproximateIndex::sync() {
  const std::size_t n = impl_->db.size(), dim = impl_->db.dim();
  constexpr std::size_t kBatch = 16384;
  std::vector<float> buf;
  while (impl_->synced < n) {
    const std::size_t b = std::min(kBatch, n - impl_->synced);
    buf.resize(b * dim);
    for (std::size_t i = 0; i < b; ++i) {
      const float* k = impl_->db.key(impl_->synced + i);
      std::copy(k, k + dim, buf.begin() + static_cast<std::ptrdiff_t>(i * dim));
    }
    impl_->ivf->add(static_cast<faiss::Index::idx_t>(b), buf.data());  // ids = database indices
    impl_->synced += b;
  }
}

std::size_t ApproximateIndex::size() const noexcept { return impl_->synced; }

std::vector<Match> ApproximateIndex::query(const float* key, std::size_t k, double t_query,
                                           double exclude_seconds) const {
  if (k == 0 || impl_->synced == 0) return {};
  const double tlim = t_query - exclude_seconds;
  faiss::SearchParametersIVF params;
  params.nprobe = impl_->config.nprobe;
  TimeSelector sel(impl_->db, tlim);
  if (tlim < std::numeric_limits<double>::infinity()) params.sel = &sel;
  std::vector<float> dist(k);
  std::vector<faiss::Index::idx_t> ids(k);
  impl_->ivf->search(1, key, static_cast<faiss::Index::idx_t>(k), dist.data(), ids.data(), &params);
  std::vector<std::pair<double, std::size_t>> found;
  for (std::size_t j = 0; j < k; ++j) {
    if (ids[j] < 0) continue;
    const auto i = static_cast<std::size_t>(ids[j]);
    found.push_back({l2_squared(key, impl_->db.key(i), impl_->db.dim()), i});
  }
  std::sort(found.begin(), found.end());
  std::vector<Match> out;
  for (const auto& [d2, i] : found) out.push_back({impl_->db.frame(i), std::sqrt(d2), i});
  return out;
}

}  // namespace dsc
