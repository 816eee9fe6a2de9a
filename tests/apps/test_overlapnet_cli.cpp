// `dsc train-overlapnet` and `dsc eval --methods overlapnet` refuse bad input with exit code 2 and
// a message naming the problem, before any training or scoring starts; a tiny training run
// writes its model and log; `dsc loop --method overlapnet` runs.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "cli_run.hpp"

namespace {

namespace fs = std::filesystem;

using dsc::test::CliRun;
using dsc::test::run_dsc;

class OverlapNetCli : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("dsc-overlapnet-cli-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string at(const std::string& name) const { return "'" + (root_ / name).string() + "'"; }
  fs::path root_;
};

}  // namespace

TEST_F(OverlapNetCli, TrainRefusesBadOptionsWithExitTwoAndATinyRunWritesItsModel) {
  if (run_dsc("train-overlapnet --help").code != 0) GTEST_SKIP() << "dsc train-overlapnet is not in this build";
  for (const auto& [args, names] :
       {std::pair{"--stride 0", "--stride"}, std::pair{"--val-stride 0", "--val-stride"},
        std::pair{"--batch 0", "batch >= 1"}, std::pair{"--train 77", "sequences/77/poses.txt"},
        std::pair{"--train 04 --val-stride 4000", "no protocol pairs"}}) {
    const CliRun r = run_dsc(std::string("train-overlapnet ") + args + " --max-frames 2 --out " + at("bad"));
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(names), std::string::npos) << args << "\n" << r.out;
    EXPECT_EQ(r.out.find("best checkpoint"), std::string::npos) << r.out;
  }
  const CliRun r = run_dsc("train-overlapnet --train 04 --max-frames 12 --stride 3 --val-stride 40 --batch 2 "
                           "--steps-per-checkpoint 2 --max-checkpoints 1 --threads 1 --out " + at("tiny"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("best checkpoint: step"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(root_ / "tiny" / "best.dscm"));
  EXPECT_TRUE(fs::exists(root_ / "tiny" / "train_log.csv"));
  // The model scores pairs in dsc eval.
  ASSERT_EQ(run_dsc("simulate --sim demo --frames 0:2 --threads 2 --out " + at("scans")).code, 0);
  const CliRun e = run_dsc("eval --input " + at("scans") + " --methods overlapnet --pairs generated "
                           "--min-index-gap 0 --time-rule none --threads 1 --out " + at("eval"),
                           "DSC_OVERLAPNET_MODEL='" + (root_ / "tiny" / "best.dscm").string() + "'");
  EXPECT_EQ(e.code, 0) << e.out;
  EXPECT_NE(e.out.find("method overlapnet"), std::string::npos) << e.out;
}

TEST_F(OverlapNetCli, EvalRefusesAMissingOrBrokenModelWithExitTwo) {
  const std::string pairs = " --pairs generated --min-index-gap 0 --time-rule none --threads 1";
  const std::string missing = (root_ / "no-such-overlapnet.dscm").string();
  CliRun r = run_dsc("eval --sim 04 --sim-frames 0:4 --methods overlapnet" + pairs + " --out " + at("e1"),
                     "DSC_OVERLAPNET_MODEL='" + missing + "'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("OverlapNet model not found"), std::string::npos) << r.out;
  {
    std::FILE* f = std::fopen((root_ / "junk.dscm").c_str(), "wb");
    std::fputs("DSCOVLP1 not a model", f);
    std::fclose(f);
  }
  r = run_dsc("eval --sim 04 --sim-frames 0:4 --methods overlapnet" + pairs + " --out " + at("e2"),
              "DSC_OVERLAPNET_MODEL='" + (root_ / "junk.dscm").string() + "'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("junk.dscm"), std::string::npos) << r.out;
}

TEST_F(OverlapNetCli, LoopRunsWithThePairwiseMethod) {
  const CliRun r = run_dsc("loop --method overlapnet --random-init 1 --sim demo --sim-root '" +
                           (fs::path(DSC_SOURCE_DIR) / "data").string() + "' --sim-frames 0:20 --out " + at("loop"));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("method overlapnet"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("20 frames in"), std::string::npos) << r.out;
}
