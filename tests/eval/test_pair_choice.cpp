// Which pair list a sequence is scored on is never a silent choice: SSC's list is found by the
// sequence id (the label, or PairSpec::sequence_id for a folder named otherwise), a missing list
// of a name that is no KITTI number is generated with a notice, an explicit file replaces both,
// and pair files of sparse folders are in the folder's frame numbers.
#include <gtest/gtest.h>

#include <fstream>
#include <memory>

#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/sources.hpp"
#include "fakes.hpp"
#include "test_data.hpp"

namespace {

using namespace dsc::eval;

// 200 frames, 1 s apart: out along x for 100 m and back, so frames i and 199 - i are one place.
OpenedSource out_and_back(const std::string& label, std::vector<std::size_t> original_index = {}) {
  std::vector<std::pair<double, double>> xz;
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) {
    xz.emplace_back(i < 100 ? i : 199 - i, 0.0);
    t.push_back(i);
  }
  OpenedSource o;
  o.source = std::make_shared<dsc::test::FakeSource>(xz, t, label);
  o.id = "fake-" + label;
  o.label = label;
  o.original_index = std::move(original_index);
  return o;
}

void write_list(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

PairSpec spec_at(const std::filesystem::path& root) {
  PairSpec s;
  s.root = root;
  s.gt.time_rule = TimeRule::None;
  return s;
}

TEST(PairChoice, SequenceIdPicksTheSscListOfAFolderNamedOtherwise) {
  const auto root = dsc::test::temp_dir("pair_choice_id");
  write_list(root / "neg_100" / "07.txt", "000150 000049 1\n000120 000010 0\n");
  auto spec = spec_at(root);
  spec.sequence_id = "07";
  PairSetInfo info;
  const auto pairs = build_pairs(out_and_back("sim07"), spec, &info);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].query, 150u);
  EXPECT_EQ(pairs[0].database, 49u);
  EXPECT_EQ(pairs[1].label, 0);
  EXPECT_NE(info.origin.find("07.txt"), std::string::npos) << info.origin;
  EXPECT_NE(info.origin.find("sequence id 07"), std::string::npos) << info.origin;
  EXPECT_TRUE(info.notice.empty()) << info.notice;
}

TEST(PairChoice, AnUnknownNameIsGeneratedWithANotice) {
  const auto root = dsc::test::temp_dir("pair_choice_unknown");
  write_list(root / "neg_100" / "07.txt", "000150 000049 1\n");
  PairSetInfo info;
  const auto pairs = build_pairs(out_and_back("sim07"), spec_at(root), &info);
  EXPECT_EQ(info.origin.rfind("generated", 0), 0u) << info.origin;
  EXPECT_NE(info.notice.find("'sim07'"), std::string::npos) << info.notice;
  EXPECT_NE(info.notice.find("--sequence-id"), std::string::npos) << info.notice;
  EXPECT_EQ(count_pairs(pairs).positives, count_pairs(generate_pairs(out_and_back("x").source->trajectory(),
                                                                     spec_at(root).gt, {}, {}))
                                              .positives);
  // A KITTI number without a list (SSC has none for 00 and 05) is generated as the protocol
  // says, without a notice; with no lists at all there is one.
  PairSetInfo kitti;
  build_pairs(out_and_back("05"), spec_at(root), &kitti);
  EXPECT_EQ(kitti.origin.rfind("generated", 0), 0u);
  EXPECT_TRUE(kitti.notice.empty()) << kitti.notice;
  PairSetInfo none;
  build_pairs(out_and_back("05"), spec_at(root / "nothing-here"), &none);
  EXPECT_NE(none.notice.find("no SSC pair lists"), std::string::npos) << none.notice;
  // Asking for generated pairs is no surprise.
  auto generated = spec_at(root);
  generated.kind = "generated";
  PairSetInfo asked;
  build_pairs(out_and_back("sim07"), generated, &asked);
  EXPECT_TRUE(asked.notice.empty());
}

TEST(PairChoice, AnExplicitFileReplacesTheList) {
  const auto root = dsc::test::temp_dir("pair_choice_file");
  write_list(root / "neg_100" / "07.txt", "000150 000049 1\n");
  write_list(root / "mine.txt", "000199 000000 1\n000198 000001 1\n000150 000010 0\n");
  auto spec = spec_at(root);
  spec.file = root / "mine.txt";
  spec.sequence_id = "07";  // the file wins
  PairSetInfo info;
  const auto pairs = build_pairs(out_and_back("07"), spec, &info);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0].query, 199u);
  EXPECT_EQ(info.origin, "pair file " + (root / "mine.txt").string());
  write_list(root / "beyond.txt", "000250 000000 1\n");
  spec.file = root / "beyond.txt";
  EXPECT_THROW(build_pairs(out_and_back("07"), spec), dsc::Error);
}

TEST(PairChoice, SparseFoldersKeepTheirFrameNumbers) {
  // A folder holding every 10th scan: local frame i is scan 10 i.
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < 200; ++i) index.push_back(10 * i);
  const auto root = dsc::test::temp_dir("pair_choice_sparse");
  write_list(root / "neg_100" / "07.txt", "001500 000490 1\n001200 000100 0\n001205 000100 0\n");
  PairSetInfo info;
  const auto src = out_and_back("07", index);
  const auto pairs = build_pairs(src, spec_at(root), &info);
  ASSERT_EQ(pairs.size(), 2u);  // scan 1205 is not in the folder
  EXPECT_EQ(pairs[0].query, 150u);
  EXPECT_EQ(pairs[0].database, 49u);
  const auto back = to_original_pairs(pairs, src.original_index);
  EXPECT_EQ(back[0].query, 1500u);
  EXPECT_EQ(back[0].database, 490u);
  EXPECT_EQ(back[1].query, 1200u);
  EXPECT_EQ(back[1].label, 0);
  // Generated pairs of a sparse folder are written in its frame numbers too.
  auto generated = spec_at(root);
  generated.kind = "generated";
  for (const auto& p : to_original_pairs(build_pairs(src, generated), src.original_index)) {
    EXPECT_EQ(p.query % 10, 0u);
    EXPECT_EQ(p.database % 10, 0u);
  }
  EXPECT_EQ(to_original_pairs(pairs, {}).front().query, 150u);  // dense: unchanged
  EXPECT_THROW(to_original_pairs({{300, 0, 1}}, index), dsc::Error);
}

}  // namespace
