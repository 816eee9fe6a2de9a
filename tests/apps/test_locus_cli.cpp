// `dsc eval --methods locus` (Locus with temporal pooling) and `dsc describe --method locus`:
// a missing or damaged segment model is refused with exit code 2 naming the file; a short
// simulated drive is described with its previous frames and scored.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli_run.hpp"
#include "dsc/descriptor_file.hpp"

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

  // dsc describe of the recording gives each frame its previous ones: frame 0 (none) is the
  // scan described alone, frame 3 (three before it) is not.
  ASSERT_EQ(run_dsc("describe --method locus --random-init 1 --input " + at("scans") + " --out " + at("all.dscd")).code, 0);
  for (const char* f : {"000000", "000003"})
    ASSERT_EQ(run_dsc("describe --method locus --random-init 1 --input '" + (scans / "velodyne" / f).string() +
                      ".bin' --out " + at(std::string(f) + ".dscd")).code, 0);
  const auto all = dsc::io::read_descriptor_file(root_ / "all.dscd");
  const auto first = dsc::io::read_descriptor_file(root_ / "000000.dscd");
  const auto fourth = dsc::io::read_descriptor_file(root_ / "000003.dscd");
  ASSERT_EQ(all.size(), 4u);
  ASSERT_EQ(all.stride(), 4096u);
  const std::vector<float> a0(all.data(0), all.data(0) + 4096), a3(all.data(3), all.data(3) + 4096);
  EXPECT_EQ(a0, first.values);
  EXPECT_NE(a3, fourth.values);

  // The four frames scored with their previous frames (the untrained network: the pipeline only).
  r = run_dsc("eval --input " + at("scans") + " --methods locus,locus-sp --random-init 1" + pairs + " --out " + at("e3"));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("locus"), std::string::npos) << r.out;
}
