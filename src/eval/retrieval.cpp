#include "dsc/eval/retrieval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>

#include <nanoflann.hpp>

#include "dsc/database.hpp"
#include "dsc/distance.hpp"

#include "dsc/error.hpp"
#include "dsc/eval/harness.hpp"
#include "random.hpp"

namespace dsc::eval {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Candidates of one query, best first: key order, then (when the key is not final) the first
// `rerank` re-ordered by similarity (ties: key order).
std::vector<std::size_t> rank_candidates(const Method& method, const Descriptor& query,
                                         const std::vector<const Descriptor*>& db,
                                         std::vector<std::pair<double, std::size_t>> by_key,
                                         std::size_t keep, std::size_t rerank, bool key_is_final) {
  keep = std::min(keep, by_key.size());
  std::partial_sort(by_key.begin(), by_key.begin() + static_cast<std::ptrdiff_t>(keep), by_key.end());
  by_key.resize(keep);
  if (!key_is_final) {
    const std::size_t r = std::min(rerank, by_key.size());
    std::vector<std::pair<double, std::size_t>> scored(r);
    for (std::size_t k = 0; k < r; ++k) {
      const double s = method.similarity(query, *db[by_key[k].second]);
      scored[k] = {std::isnan(s) ? std::numeric_limits<double>::infinity() : -s, k};
    }
    std::stable_sort(scored.begin(), scored.end());
    std::vector<std::pair<double, std::size_t>> head(r);
    for (std::size_t k = 0; k < r; ++k) head[k] = by_key[scored[k].second];
    std::copy(head.begin(), head.end(), by_key.begin());
  }
  std::vector<std::size_t> out(by_key.size());
  for (std::size_t k = 0; k < by_key.size(); ++k) out[k] = by_key[k].second;
  return out;
}

std::string size_string(const Descriptor& d) {
  if (d.rows <= 1) return std::to_string(d.cols ? d.cols : d.values.size());
  return std::to_string(d.rows) + "x" + std::to_string(d.cols);
}

struct KeyMatrix {
  std::size_t n = 0, dim = 0;
  std::vector<float> data;
  std::size_t kdtree_get_point_count() const { return n; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return data[i * dim + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};

}  // namespace

RecallResult evaluate_recall(const Method& method, const std::vector<Descriptor>& descriptors,
                             const Trajectory& trajectory, const RecallConfig& config, int threads,
                             const ProgressFn& progress) {
  const std::size_t n = descriptors.size();
  if (n > trajectory.size())
    throw Error("evaluate_recall: " + std::to_string(n) + " descriptors but " +
                std::to_string(trajectory.size()) + " poses");
  if (config.exclude_seconds > 0 && !trajectory.has_times())
    throw Error("evaluate_recall: exclude_seconds needs the trajectory's times");
  const RetrievalTraits traits = method.retrieval();
  RecallResult res;
  res.k_percent = static_cast<std::size_t>(std::max(1.0, std::round(config.percent / 100.0 * double(n))));
  const std::size_t list_len = std::max<std::size_t>(static_cast<std::size_t>(std::max(1, config.candidates)), res.k_percent);
  std::vector<int> first_hit(n, -2);  // -2: not a query; -1: no hit in the list; else rank
  std::vector<Descriptor const*> db(n);
  for (std::size_t i = 0; i < n; ++i) db[i] = &descriptors[i];
  std::size_t done = 0;
  std::mutex mutex;
  parallel_for(n, threads, [&](std::size_t i) {
    const long long end = static_cast<long long>(i) - config.exclude_frames;
    if (end > 0) {
      const auto xi = trajectory.ground_xz(i);
      std::vector<std::pair<double, std::size_t>> by_key;
      const auto qkeys = method.query_keys(descriptors[i]);
      bool has_match = false;
      for (std::size_t j = 0; j < static_cast<std::size_t>(end); ++j) {
        if (config.exclude_seconds > 0 &&
            std::abs(trajectory.times[i] - trajectory.times[j]) <= config.exclude_seconds)
          continue;
        has_match = has_match || (trajectory.ground_xz(j) - xi).norm() <= config.match_radius_m;
        double d2 = std::numeric_limits<double>::infinity();
        for (const auto& qk : qkeys) {
          if (qk.size() != descriptors[j].key.size() || descriptors[j].key.empty())
            throw Error("evaluate_recall: frame " + std::to_string(j) + " has no key of the query's size",
                        Error::Kind::Internal);
          d2 = std::min(d2, l2_squared(qk.data(), descriptors[j].key.data(), qk.size()));
        }
        by_key.push_back({d2, j});
      }
      if (has_match) {
        const auto ranked = rank_candidates(method, descriptors[i], db, std::move(by_key), list_len,
                                            static_cast<std::size_t>(std::max(1, traits.candidates)),
                                            traits.key_is_final);
        int hit = -1;
        for (std::size_t k = 0; k < ranked.size() && hit < 0; ++k)
          if ((trajectory.ground_xz(ranked[k]) - xi).norm() <= config.match_radius_m) hit = static_cast<int>(k);
        first_hit[i] = hit;
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (progress && (done % 64 == 0 || done == n)) progress(done, n, "queries");
  });
  res.hits_at_k.assign(list_len, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (first_hit[i] == -2) continue;
    ++res.queries;
    if (first_hit[i] < 0) continue;
    const auto r = static_cast<std::size_t>(first_hit[i]);
    for (std::size_t k = r; k < list_len; ++k) res.hits_at_k[k]++;
    res.hits_at_1 += r == 0;
    res.hits_at_percent += r < res.k_percent;
  }
  return res;
}

TimingResult time_retrieval(const Method& method, const std::vector<const Descriptor*>& database,
                            const TimingConfig& config) {
  if (database.empty()) throw Error("time_retrieval: empty database");
  const std::size_t dim = database[0]->key.size();
  if (dim == 0) throw Error("time_retrieval: method '" + method.name() + "' gives no key");
  TimingResult r;
  r.method = method.name();
  r.size = size_string(*database[0]);
  r.database = database.size();
  r.key_dim = dim;
  const RetrievalTraits traits = method.retrieval();
  const std::size_t exclude = static_cast<std::size_t>(std::max(0, config.exclude_self));
  const std::size_t k = std::min(database.size(),
                                 (traits.key_is_final ? 1 : static_cast<std::size_t>(std::max(1, traits.candidates))) + exclude);
  // Query frames: distinct, seeded.
  SplitMix64 rng(config.seed);
  std::set<std::size_t> picked;
  const std::size_t nq = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, config.queries)), database.size());
  while (picked.size() < nq) picked.insert(static_cast<std::size_t>(rng.below(database.size())));
  r.query_ids.assign(picked.begin(), picked.end());

  KeyMatrix keys;
  keys.n = database.size();
  keys.dim = dim;
  keys.data.reserve(keys.n * dim);
  for (const auto* d : database) {
    if (d->key.size() != dim) throw Error("time_retrieval: keys of different dimensions", Error::Kind::Internal);
    keys.data.insert(keys.data.end(), d->key.begin(), d->key.end());
  }
  auto answer = [&](std::size_t q, std::vector<std::pair<double, std::size_t>> found) {
    found.erase(std::remove_if(found.begin(), found.end(), [&](const auto& f) { return exclude && f.second == q; }),
                found.end());
    const std::size_t keep = found.size();
    const auto ranked = rank_candidates(method, *database[q], database, std::move(found), keep,
                                        static_cast<std::size_t>(std::max(1, traits.candidates)), traits.key_is_final);
    return ranked.empty() ? q : ranked[0];
  };
  // Several query keys (Method::query_keys): each is searched; an entry keeps its smallest distance.
  auto add_found = [](std::vector<std::pair<double, std::size_t>>& found, double d2, std::size_t i) {
    for (auto& f : found)
      if (f.second == i) {
        f.first = std::min(f.first, d2);
        return;
      }
    found.push_back({d2, i});
  };
  auto query_keys = [&](std::size_t q) {
    auto qkeys = method.query_keys(*database[q]);
    for (const auto& qk : qkeys)
      if (qk.size() != dim) throw Error("time_retrieval: a query key of another dimension", Error::Kind::Internal);
    return qkeys;
  };
  double query_s = 0;
  if (static_cast<int>(dim) <= config.kdtree_max_dim) {
    using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, KeyMatrix>, KeyMatrix, -1,
                                                     std::uint32_t>;
    r.index = "nanoflann KD-tree";
    const auto t0 = std::chrono::steady_clock::now();
    Tree tree(static_cast<int>(dim), keys, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    r.build_s = seconds_since(t0);
    std::vector<std::uint32_t> idx(k);
    std::vector<float> dist(k);
    for (std::size_t q : r.query_ids) {
      const auto t1 = std::chrono::steady_clock::now();
      std::vector<std::pair<double, std::size_t>> found;
      for (const auto& qk : query_keys(q)) {
        const std::size_t got = tree.knnSearch(qk.data(), k, idx.data(), dist.data());
        for (std::size_t i = 0; i < got; ++i) add_found(found, dist[i], idx[i]);
      }
      r.answers.push_back(answer(q, std::move(found)));
      query_s += seconds_since(t1);
    }
  } else {
    // Above the KD-tree's useful dimension: the project's exact database (int8 bound pass +
    // exact re-rank, docs/database.md), ~20x faster than FAISS IndexFlatL2 single queries here.
    r.index = "dsc::Database (exact)";
    const auto t0 = std::chrono::steady_clock::now();
    Database index(dim);
    for (std::size_t i = 0; i < keys.n; ++i) index.add(&keys.data[i * dim], static_cast<FrameId>(i), 0.0);
    r.build_s = seconds_since(t0);
    for (std::size_t q : r.query_ids) {
      const auto t1 = std::chrono::steady_clock::now();
      std::vector<std::pair<double, std::size_t>> found;
      for (const auto& qk : query_keys(q))
        for (const auto& m : index.query(qk, k)) add_found(found, m.distance * m.distance, m.index);
      r.answers.push_back(answer(q, std::move(found)));
      query_s += seconds_since(t1);
    }
  }
  r.one_frame_ms = 1e3 * query_s / static_cast<double>(nq);
  r.total_s = r.build_s + query_s;
  r.avg_s = r.total_s / static_cast<double>(nq);
  return r;
}

}  // namespace dsc::eval
