// `dsc train-sgpr` and `dsc eval --methods sgpr` refuse bad input with exit code 2 and a message
// naming the problem, before any training or scoring starts; `dsc loop --method sgpr` runs.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "cli_run.hpp"

namespace {

namespace fs = std::filesystem;

using dsc::test::CliRun;
using dsc::test::run_dsc;

class SgprCli : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("dsc-sgpr-cli-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string at(const std::string& name) const { return "'" + (root_ / name).string() + "'"; }
  fs::path root_;
};

}  // namespace

TEST_F(SgprCli, TrainSgprRefusesBadOptionsWithExitTwo) {
  if (run_dsc("train-sgpr --help").code != 0) GTEST_SKIP() << "dsc train-sgpr is not in this build";
  for (const auto& [args, names] :
       {std::pair{"--stride 0", "--stride"}, std::pair{"--val-stride 0", "--val-stride"},
        std::pair{"--label-noise 1.5", "--label-noise"}, std::pair{"--label-confusion -0.1", "--label-confusion"},
        std::pair{"--train 77 --max-frames 2", "sequences/77/poses.txt"}}) {
    const CliRun r = run_dsc(std::string("train-sgpr ") + args + " --out " + at("train"));
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(names), std::string::npos) << args << "\n" << r.out;
    EXPECT_EQ(r.out.find("best checkpoint"), std::string::npos) << r.out;
  }
}

TEST_F(SgprCli, EvalSgprRefusesUnlabelledScansAndAMissingModelWithExitTwo) {
  // Two simulated frames of the demo drive (labelled), and the same scans without their labels.
  const fs::path scans = root_ / "scans";
  ASSERT_EQ(run_dsc("simulate --sim demo --frames 0:2 --threads 2 --out '" + scans.string() + "'").code, 0);
  fs::copy(scans, root_ / "unlabelled", fs::copy_options::recursive);
  fs::remove_all(root_ / "unlabelled" / "labels");
  const std::string pairs = " --pairs generated --min-index-gap 0 --time-rule none --threads 1";

  CliRun r = run_dsc("eval --input " + at("unlabelled") + " --methods sgpr --random-init 1" + pairs + " --out " + at("e1"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("sgpr needs a SemanticKITTI label per point"), std::string::npos) << r.out;

  const std::string missing = (root_ / "no-such-sgpr.dscm").string();
  r = run_dsc("eval --input " + at("scans") + " --methods sgpr" + pairs + " --out " + at("e2"),
              "DSC_SGPR_MODEL='" + missing + "'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SGPR model not found"), std::string::npos) << r.out;

  // A labelled scan pair is scored (the untrained network: the pipeline, not the model).
  r = run_dsc("eval --input " + at("scans") + " --methods sgpr --random-init 1" + pairs + " --out " + at("e3"));
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST_F(SgprCli, LoopRunsWithThePairwiseMethod) {
  // A few frames of the demo drive: every candidate is scored by the network (untrained here).
  const CliRun r = run_dsc("loop --method sgpr --random-init 1 --sim demo --sim-root '" +
                           (fs::path(DSC_SOURCE_DIR) / "data").string() + "' --sim-frames 0:20 --out " + at("loop"));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("method sgpr"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("20 frames in"), std::string::npos) << r.out;
}
