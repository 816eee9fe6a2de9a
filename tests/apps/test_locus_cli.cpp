// `dsc eval --methods locus` (Locus with temporal pooling) and `dsc describe --method locus`:
// a missing or damaged segment model is refused with exit code 2 naming the file; a short
// simulated drive is described with its previous frames and scored.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli_run.hpp"

namespace {

namespace fs = std::filesystem;

using dsc::test::CliRun;
using dsc::test::run_dsc;

class LocusCli : public dsc::test::CliTempDir {
 protected:
  LocusCli() : CliTempDir("locus-cli") {}
};

}  // namespace

TEST_F(LocusCli, RefusesAMissingOrDamagedModelAndScoresADrive) {
  const fs::path scans = root_ / "scans";
  ASSERT_EQ(run_dsc("simulate --sim demo --frames 0:4 --threads 2 --out '" + scans.string() + "'").code, 0);
  const std::string pairs = " --pairs generated --min-index-gap 0 --time-rule none --threads 1";

  const std::string missing = (root_ / "no-such-locus.dscm").string();
  CliRun r = run_dsc("eval --input " + at("scans") + " --methods locus" + pairs + " --out " + at("e1"),
                     "DSC_LOCUS_MODEL='" + missing + "'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Locus model not found"), std::string::npos) << r.out;

  const fs::path damaged = root_ / "damaged.dscm";
  std::ofstream(damaged) << "DSCLOCUS but not a model";
  for (const std::string& cmd :
       {"eval --input " + at("scans") + " --methods locus" + pairs + " --out " + at("e2"),
        "describe --method locus --input '" + (scans / "velodyne" / "000000.bin").string() + "' --out " + at("d.dscd")}) {
    r = run_dsc(cmd, "DSC_LOCUS_MODEL='" + damaged.string() + "'");
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find(damaged.string()), std::string::npos) << cmd << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(root_ / "d.dscd"));

  // The four frames scored with their previous frames (the untrained network: the pipeline only).
  r = run_dsc("eval --input " + at("scans") + " --methods locus,locus-sp --random-init 1" + pairs + " --out " + at("e3"));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("locus"), std::string::npos) << r.out;
}
