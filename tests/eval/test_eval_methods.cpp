// The evaluation with the real methods on the real scans of ../shared/data: Scan Context must
// rank the real reverse revisit of KITTI 08 (720/1500, 3.45 m apart) above every real negative
// (the 00 scans and 00 x 08 pairs), and the score file must give the same F1max/EP by the
// brute-force path.
#include <gtest/gtest.h>

#include <algorithm>

#include "dsc/error.hpp"
#include "dsc/eval/eval.hpp"
#include "dsc/eval/methods.hpp"
#include "dsc/eval/sources.hpp"
#include "test_data.hpp"

using namespace dsc::eval;

TEST(EvalMethods, FactoryKnowsTheBaselines) {
  const auto names = available_methods();
  for (const char* n : {"sc", "isc", "m2dp", "iris", "ssc", "ssc-nicp"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // The probe scan is labelled, so the semantic method gets a fingerprint too.
  EXPECT_NE(make_method_entry("ssc").fingerprint, make_method_entry("sc").fingerprint);
  EXPECT_NE(make_method_entry("ssc-nicp").fingerprint, make_method_entry("ssc").fingerprint);
  EXPECT_THROW(make_method("nope"), dsc::Error);
  const auto a = make_method_entry("sc"), b = make_method_entry("sc");
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  EXPECT_NE(a.fingerprint, make_method_entry("isc").fingerprint);
  EXPECT_EQ(parse_method_list("sc, isc,sc"), (std::vector<std::string>{"sc", "isc"}));
}

TEST(EvalMethods, DscYawHypothesesNames) {
  EXPECT_EQ(dsc_yaw_hypotheses("dsc"), 1);
  EXPECT_EQ(dsc_yaw_hypotheses("dsc-yaw2"), 2);
  EXPECT_EQ(dsc_yaw_hypotheses("dsc-yaw12"), 12);
  EXPECT_EQ(dsc_yaw_hypotheses("dsc-yaw360"), 360);
  // Not DSC names: no count, one hypothesis spelt out, leading zero, too many, trailing text.
  for (const char* n : {"sc", "dsc-yaw", "dsc-yaw1", "dsc-yaw02", "dsc-yaw361", "dsc-yaw2x", "dsc-yaw-2", "dscyaw2"})
    EXPECT_EQ(dsc_yaw_hypotheses(n), 0) << n;
  EXPECT_THROW(make_method("dsc-yaw1"), dsc::Error);
#ifdef DSC_EVAL_HAVE_MODEL
  MethodOptions o;
  o.random_init_seed = 3;
  const auto m = make_method("dsc-yaw6", o);
  EXPECT_EQ(m->name(), "dsc-yaw6");
  EXPECT_EQ(make_method("dsc", o)->name(), "dsc");
  // The signature weight (-sigP, P = 100 w) and the canonical heading, in the order name() gives.
  for (const char* n : {"dsc-sig50", "dsc-yaw12-sig125", "dsc-sig100-canon", "dsc-yaw2-canon", "dsc-sig5"})
    EXPECT_EQ(make_method(n, o)->name(), n);
  for (const char* n : {"dsc-sig", "dsc-sig0", "dsc-sig050", "dsc-sig1001", "dsc-sigx"})
    EXPECT_THROW(make_method(n, o), dsc::Error) << n;
  // An untrained network's file has no signature weight: -nosig is plain dsc.
  EXPECT_EQ(make_method("dsc-nosig", o)->name(), "dsc");
  EXPECT_NE(make_method_entry("dsc-yaw6", o).fingerprint, make_method_entry("dsc", o).fingerprint);
  // Locus-SP: untrained weights from a seed, a missing model file refused.
  EXPECT_EQ(make_method("locus-sp", o)->name(), "locus-sp");
  MethodOptions missing;
  missing.locus_model = "/nonexistent/locus.dscm";
  EXPECT_THROW(make_method("locus-sp", missing), dsc::Error);
  const auto all = parse_method_list("all");
  EXPECT_EQ(std::find(all.begin(), all.end(), "locus-sp"), all.end());
  // Locus (temporal pooling): the same segment network, three previous frames, its own cache.
  const auto locus = make_method("locus", o);
  EXPECT_EQ(locus->name(), "locus");
  EXPECT_EQ(locus->past_frames(), 3);
  EXPECT_EQ(make_method("locus-sp", o)->past_frames(), 0);
  EXPECT_NE(make_method_entry("locus", o).fingerprint, make_method_entry("locus-sp", o).fingerprint);
  EXPECT_THROW(make_method("locus", missing), dsc::Error);
  EXPECT_EQ(std::find(all.begin(), all.end(), "locus"), all.end());
#endif
}

TEST(EvalMethods, ScanContextOnTheRealReverseRevisit) {
  DSC_REQUIRE_SHARED_DATA();
  const auto seqs = dsc::test::shared_data() / "kitti" / "sequences";
  const auto src = concat_sources({open_kitti(seqs / "00", true), open_kitti(seqs / "08", true)});
  ASSERT_EQ(src.source->size(), 13u);
  PairSpec spec;
  spec.kind = "generated";
  spec.gt.positive_distance_m = 5.0;  // the revisit is 3.45 m apart
  spec.gt.min_index_gap = 0;
  spec.gt.time_rule = TimeRule::PositivesOnly;  // drops the 00 neighbours (< 1 s apart)
  PairSetInfo info;
  const auto pairs = build_pairs(src, spec, &info);
  EXPECT_EQ(info.after.positives, 1u);
  EXPECT_EQ(info.after.negatives, 54u);
  const auto dir = dsc::test::temp_dir("eval_methods");
  PairEvalOptions opt;
  opt.out_dir = dir;
  opt.plots = false;
  const auto r = run_pair_evaluation({{src.source, src.id, "real", pairs}}, {make_method_entry("sc")}, opt);
  EXPECT_DOUBLE_EQ(r.cells[0][0].metrics.f1_max, 1.0);
  EXPECT_DOUBLE_EQ(r.cells[0][0].metrics.ep, 1.0);
  // SC distance of the revisit: 0.2198 (scan-context-reference.md) -> similarity -0.22.
  EXPECT_NEAR(r.cells[0][0].metrics.f1_threshold, -0.2198, 0.005);
  std::vector<double> s;
  std::vector<int> l;
  read_score_label(dir / "scores/none/sc/real.txt", s, l);
  // Brute force: the positive's score is above every negative's.
  double pos = -1e9, best_neg = -1e9;
  for (std::size_t i = 0; i < s.size(); ++i) (l[i] ? pos : best_neg) = std::max(l[i] ? pos : best_neg, s[i]);
  EXPECT_GT(pos, best_neg);
}
