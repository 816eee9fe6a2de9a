// Retrieval recall, retrieval timing, the whole pair evaluation with files, tables and plots —
// on fake sources and methods with exactly known answers.
#include <gtest/gtest.h>

#ifdef DSC_TEST_PLOTS
#include <cairo.h>
#endif

#include <filesystem>
#include <optional>
#include <utility>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/eval.hpp"
#include "dsc/eval/plot.hpp"
#include "fakes.hpp"
#include "test_data.hpp"

using namespace dsc::eval;
using dsc::test::FakeMethod;
using dsc::test::FakeSource;

namespace {

// Out along z = 0 (x = 0..99), back along z = 1 (x = 99..0); 1 s a frame.
std::shared_ptr<FakeSource> out_and_back() {
  std::vector<std::pair<double, double>> xz;
  std::vector<double> t;
  for (int i = 0; i < 100; ++i) xz.push_back({i, 0});
  for (int i = 0; i < 100; ++i) xz.push_back({99 - i, 1});
  for (int i = 0; i < 200; ++i) t.push_back(i);
  return std::make_shared<FakeSource>(xz, t);
}

// Every scan looks the same.
class ConstMethod : public dsc::Method {
 public:
  std::string name() const override { return "const"; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override {
    dsc::Descriptor d;
    d.rows = 1;
    d.cols = 1;
    d.values = {1.f};
    d.key = {1.f};
    return d;
  }
  double similarity(const dsc::Descriptor&, const dsc::Descriptor&) const override { return 0.0; }
};

// A method that sees the heading, as DSC does: frames on the way back (z > 0.5) are described
// mirrored, row 0 = (-x, z), and row 1 is the description at the other heading, (x, z) (on the
// way out row 0 = (x, z), row 1 = (-x, z)). With `multi` every row is a query key (DSC with two
// yaw hypotheses); without, only row 0 is.
class HeadingMethod : public dsc::Method {
 public:
  explicit HeadingMethod(bool multi) : multi_(multi) {}
  std::string name() const override { return multi_ ? "heading-2" : "heading-1"; }
  dsc::Descriptor describe(const dsc::PointCloud& c) const override {
    const float x = c.points.at(0).x, z = c.points.at(0).y, s = z > 0.5f ? -1.f : 1.f;
    dsc::Descriptor d;
    d.rows = 2;
    d.cols = 2;
    d.values = {s * x, z, -s * x, z};
    d.key = {s * x, z};
    return d;
  }
  double similarity(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    auto dist = [&](int ra, int rb) {
      return std::hypot(a.values[2 * ra] - b.values[2 * rb], a.values[2 * ra + 1] - b.values[2 * rb + 1]);
    };
    return multi_ ? -std::min({dist(0, 0), dist(1, 0), dist(0, 1)}) : -dist(0, 0);
  }
  dsc::RetrievalTraits retrieval() const override { return {false, 5}; }
  std::vector<std::vector<float>> query_keys(const dsc::Descriptor& d) const override {
    if (!multi_) return {d.key};
    return {d.key, {d.values[2], d.values[3]}};
  }

 private:
  bool multi_;
};

// Says every pair's relative yaw is 0.1 rad (the fake drive never turns: the truth is 0).
class YawMethod : public ConstMethod {
 public:
  std::string name() const override { return "yaw"; }
  std::optional<double> relative_yaw(const dsc::Descriptor&, const dsc::Descriptor&) const override { return 0.1; }
};

std::vector<dsc::Descriptor> describe_all(const dsc::FrameSource& s, const dsc::Method& m) {
  std::vector<dsc::Descriptor> d;
  for (std::size_t i = 0; i < s.size(); ++i) d.push_back(m.describe(s.frame(i)));
  return d;
}

// time_retrieval over every frame of `src` with the KD-tree and with the exact database.
std::pair<TimingResult, TimingResult> time_with_both_indexes(const dsc::Method& m, const dsc::FrameSource& src,
                                                             std::uint64_t seed) {
  const auto d = describe_all(src, m);
  std::vector<const dsc::Descriptor*> db;
  for (const auto& x : d) db.push_back(&x);
  TimingConfig cfg;
  cfg.seed = seed;
  auto kd = time_retrieval(m, db, cfg);
  cfg.kdtree_max_dim = 0;
  return {std::move(kd), time_retrieval(m, db, cfg)};
}

bool is_png(const std::filesystem::path& p, int w, int h) {
  const std::string b = dsc::read_file(p);
  if (b.size() < 24 || b.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || b.compare(12, 4, "IHDR") != 0) return false;
  auto be32 = [&](std::size_t o) {
    return (static_cast<unsigned char>(b[o]) << 24) | (static_cast<unsigned char>(b[o + 1]) << 16) |
           (static_cast<unsigned char>(b[o + 2]) << 8) | static_cast<unsigned char>(b[o + 3]);
  };
  if (be32(16) != w || be32(20) != h) return false;
#ifndef DSC_TEST_PLOTS
  return true;
#else
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  const bool ok = cairo_surface_status(s) == CAIRO_STATUS_SUCCESS && cairo_image_surface_get_width(s) == w;
  cairo_surface_destroy(s);
  return ok;
#endif
}

// The PNGs of an evaluation: drawn and readable where the build has plots (DSC_BUILD_PLOTS),
// absent where it has none.
void expect_plot(const std::filesystem::path& p, int w, int h) {
  EXPECT_EQ(plots_available(), std::filesystem::exists(p)) << p;
  if (plots_available()) {
    EXPECT_TRUE(is_png(p, w, h)) << p;
  }
}

}  // namespace

TEST(Recall, ExactOnAnOutAndBackDrive) {
  const auto src = out_and_back();
  // Queries: frames 123..199 (the first with a database frame within 5 m beyond the 50-frame
  // exclusion is 123 at x = 76: frame 72 is 4.12 m away).
  for (bool final_key : {true, false}) {
    FakeMethod m(final_key);
    const auto r = evaluate_recall(m, describe_all(*src, m), src->trajectory());
    EXPECT_EQ(r.queries, 77u);
    EXPECT_EQ(r.hits_at_1, 77u);
    EXPECT_EQ(r.k_percent, 2u);
    EXPECT_DOUBLE_EQ(r.recall_at_1(), 1.0);
  }
  // A method that sees nothing ranks by frame index (ties): top-1 is frame 0, a hit for x <= 4
  // (frames 195..199); top-2 adds frame 1, a hit for x <= 5 (194..199).
  ConstMethod c;
  const auto r = evaluate_recall(c, describe_all(*src, c), src->trajectory());
  EXPECT_EQ(r.queries, 77u);
  EXPECT_EQ(r.hits_at_1, 5u);
  EXPECT_EQ(r.hits_at_percent, 6u);
  EXPECT_EQ(r.hits_at_k[1], 6u);
  // The time exclusion removes the database frames <= 140 s before: fewer queries.
  RecallConfig cfg;
  cfg.exclude_seconds = 140;
  EXPECT_LT(evaluate_recall(c, describe_all(*src, c), src->trajectory(), cfg).queries, 77u);
}

TEST(Recall, EveryQueryKeySearches) {
  // The way back is described mirrored: with its key alone a query finds the frame at x = 0
  // (the nearest mirrored key), a hit only for x <= 4; with both keys every query is a hit.
  const auto src = out_and_back();
  HeadingMethod one(false), two(true);
  const auto r1 = evaluate_recall(one, describe_all(*src, one), src->trajectory());
  const auto r2 = evaluate_recall(two, describe_all(*src, two), src->trajectory());
  EXPECT_EQ(r1.queries, 77u);
  EXPECT_EQ(r1.hits_at_1, 5u);
  EXPECT_EQ(r2.queries, 77u);
  EXPECT_EQ(r2.hits_at_1, 77u);
  // Retrieval timing, both indexes: the nearest is the other leg's frame at the query's x, found
  // by the second key (frames 2 m apart along a leg, the legs 1 m apart).
  std::vector<std::pair<double, double>> xz;
  for (int i = 0; i < 100; ++i) xz.push_back({2.0 * i, 0});
  for (int i = 0; i < 100; ++i) xz.push_back({2.0 * (99 - i), 1});
  const FakeSource wide(xz, std::vector<double>(200, 0.0));
  const auto [kd, flat] = time_with_both_indexes(two, wide, 3);
  EXPECT_EQ(kd.answers, flat.answers);
  for (std::size_t k = 0; k < kd.query_ids.size(); ++k) {
    const std::size_t q = kd.query_ids[k];
    EXPECT_EQ(kd.answers[k], 199 - q) << "query " << q;
  }
}

TEST(Timing, KdTreeAndExactDatabaseGiveTheSameAnswers) {
  std::vector<std::pair<double, double>> xz;
  std::vector<double> t;
  for (int i = 0; i < 300; ++i) {
    xz.push_back({i + 0.001 * i * i, 0});  // the left neighbour is always the nearest
    t.push_back(i);
  }
  FakeSource src(xz, t);
  for (bool final_key : {true, false}) {
    FakeMethod m(final_key);
    const auto [kd, flat] = time_with_both_indexes(m, src, 5);
    EXPECT_EQ(kd.index, "nanoflann KD-tree");
    EXPECT_EQ(flat.index, "dsc::Database (exact)");
    ASSERT_EQ(kd.query_ids.size(), 10u);
    EXPECT_EQ(kd.query_ids, flat.query_ids);
    EXPECT_EQ(kd.answers, flat.answers);
    for (std::size_t k = 0; k < kd.query_ids.size(); ++k)
      EXPECT_EQ(kd.answers[k], kd.query_ids[k] == 0 ? 1u : kd.query_ids[k] - 1);
    EXPECT_EQ(kd.size, "2");
    EXPECT_EQ(kd.database, 300u);
    EXPECT_GE(kd.total_s, kd.build_s);
  }
}

TEST(PairEvaluation, EndToEndWithFilesCacheTablesAndPlots) {
  const auto dir = dsc::test::temp_dir("pair_eval");
  const auto src = out_and_back();
  GroundTruthConfig gt;
  gt.negatives_per_positive = 10;
  EvalSequence seq{src, "fake-oab", "00", apply_time_rule(generate_pairs(src->trajectory(), gt), src->trajectory(), gt)};
  ASSERT_GT(count_pairs(seq.pairs).positives, 0u);
  auto method = std::make_shared<FakeMethod>(true, "fake");
  auto coarse = std::make_shared<FakeMethod>(false, "coarse");
  std::vector<MethodEntry> methods{{"fake", method, "1"}, {"coarse", coarse, "2"}};
  PairEvalOptions opt;
  opt.describe.cache_dir = dir / "cache";
  opt.out_dir = dir / "out";
  const auto r = run_pair_evaluation({seq}, methods, opt);
  // Positives are < 3 m apart, negatives > 20 m: similarity = -distance separates them exactly.
  EXPECT_DOUBLE_EQ(r.cells[0][0].metrics.f1_max, 1.0);
  EXPECT_DOUBLE_EQ(r.cells[0][0].metrics.ep, 1.0);
  EXPECT_EQ(r.cells[0][0].describe.computed, frames_of(seq.pairs).size());
  const int loads = src->loads.load();
  EXPECT_EQ(static_cast<std::size_t>(loads), frames_of(seq.pairs).size());

  const auto score_file = dir / "out/scores/none/fake/00.txt";
  std::vector<double> s;
  std::vector<int> l;
  read_score_label(score_file, s, l);
  EXPECT_EQ(s.size(), seq.pairs.size());
  EXPECT_DOUBLE_EQ(pair_metrics(s, l).f1_max, 1.0);
  expect_plot(dir / "out/plots/pr_none_00.png", 800, 800);
  expect_plot(dir / "out/plots/loops_none_fake_00.png", 800, 800);

  // Second run: the cache answers, nothing is loaded.
  const auto r2 = run_pair_evaluation({seq}, methods, opt);
  EXPECT_EQ(src->loads.load(), loads);
  EXPECT_EQ(r2.cells[0][0].describe.cached, frames_of(seq.pairs).size());
  EXPECT_EQ(r2.cells[0][0].scores, r.cells[0][0].scores);

  const std::string table = f1_ep_table(r);
  EXPECT_NE(table.find("| Methods | 00 | Mean |"), std::string::npos);
  EXPECT_NE(table.find("| fake | 1.000/1.000 | 1.000/1.000 |"), std::string::npos);
  EXPECT_NE(f1_table({&r, &r2}, {"Rot", "Occ"}).find("| Methods | Rot 00 | Rot Mean | Occ 00 | Occ Mean |"),
            std::string::npos);
  // No method here estimates a yaw: no yaw errors, no table.
  EXPECT_TRUE(r.cells[0][0].yaw_errors_deg.empty());
  EXPECT_EQ(yaw_error_table(r), "");
  const std::string csv = pair_results_csv({&r});
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);

  // Query-side perturbation: both descriptor sets are made, the database side unperturbed.
  opt.side = PerturbSide::Query;
  opt.describe.perturbation.rotate = true;
  opt.plots = false;
  const auto r3 = run_pair_evaluation({seq}, methods, opt);
  EXPECT_TRUE(std::filesystem::exists(dir / "out/scores/rot-s0/fake/00.txt"));
  EXPECT_LT(r3.cells[0][0].metrics.f1_max, 1.0);  // a rotated point is somewhere else
}

TEST(PairEvaluation, RelativeYawErrorOnEveryPositive) {
  const auto src = out_and_back();
  GroundTruthConfig gt;
  gt.negatives_per_positive = 10;
  EvalSequence seq{src, "fake-oab", "00", apply_time_rule(generate_pairs(src->trajectory(), gt), src->trajectory(), gt)};
  const std::size_t positives = count_pairs(seq.pairs).positives;
  ASSERT_GT(positives, 0u);
  std::vector<MethodEntry> methods{{"const", std::make_shared<ConstMethod>(), "1"},
                                   {"yaw", std::make_shared<YawMethod>(), "2"}};
  const auto r = run_pair_evaluation({seq}, methods, PairEvalOptions{});
  EXPECT_TRUE(r.cells[0][0].yaw_errors_deg.empty());
  ASSERT_EQ(r.cells[1][0].yaw_errors_deg.size(), positives);
  for (double e : r.cells[1][0].yaw_errors_deg) EXPECT_NEAR(e, 0.1 * 180 / M_PI, 1e-9);
  EXPECT_EQ(yaw_error_table(r), "| Methods | 00 | All |\n|---|---|---|\n| yaw | 5.7 / 5.7 | 5.7 / 5.7 |\n");
  // Under a perturbation the truth is unknown: nothing is measured.
  PairEvalOptions rot;
  rot.describe.perturbation.rotate = true;
  EXPECT_TRUE(run_pair_evaluation({seq}, methods, rot).cells[1][0].yaw_errors_deg.empty());
}

#ifndef DSC_TEST_PLOTS
TEST(Plots, RefusedWithoutPlotsInTheBuild) {
  EXPECT_FALSE(plots_available());
  const auto dir = dsc::test::temp_dir("plots");
  const auto src = out_and_back();
  EXPECT_THROW(plot_loops(dir / "l.png", "t", src->trajectory(), {{150, 49, 1}}, {0.9}, 0.5), dsc::Error);
  EXPECT_THROW(plot_pr_curves(dir / "pr.png", "t", {{"a", precision_recall_curve({0.9}, {1})}}), dsc::Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "l.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "pr.png"));
}
#else
TEST(Plots, LoopCountsAndBadInput) {
  ASSERT_TRUE(plots_available());
  const auto dir = dsc::test::temp_dir("plots");
  const auto src = out_and_back();
  std::vector<Pair> pairs{{150, 49, 1}, {160, 39, 1}, {150, 10, 0}};
  const auto c = plot_loops(dir / "l.png", "t", src->trajectory(), pairs, {0.9, 0.1, 0.95}, 0.5);
  EXPECT_EQ(c.true_positives, 1u);
  EXPECT_EQ(c.missed, 1u);
  EXPECT_EQ(c.false_positives, 1u);
  EXPECT_TRUE(is_png(dir / "l.png", 800, 800));
  EXPECT_THROW(plot_loops(dir / "x.png", "t", src->trajectory(), pairs, {0.9}, 0.5), dsc::Error);
  PlotConfig small;
  small.width = 320;
  small.height = 240;
  plot_pr_curves(dir / "pr.png", "t", {{"a", precision_recall_curve({0.9, 0.8, 0.7}, {1, 0, 1})}}, small);
  EXPECT_TRUE(is_png(dir / "pr.png", 320, 240));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}
#endif
