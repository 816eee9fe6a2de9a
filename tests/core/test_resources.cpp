// Resource lookup (dsc/resources.hpp) in the build tree, and the data that ships with dsc.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "dsc/resources.hpp"

namespace {

std::size_t count_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

// Sets an environment variable for one scope, restoring it after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_) ::setenv(name_, old_.c_str(), 1);
    else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

}  // namespace

TEST(Resources, BuildTreeIsLaidOutLikeAnInstall) {
  // This test runs from build/tests/core/: build/share/dsc is two levels up.
  const auto root = dsc::shipped_resource_dir();
  ASSERT_FALSE(root.empty());
  EXPECT_EQ(root.filename(), "dsc");
  EXPECT_EQ(root.parent_path().filename(), "share");
  EXPECT_TRUE(std::filesystem::exists(root / "models" / "dsc-default.dscm"));
  EXPECT_TRUE(std::filesystem::exists(root / "data" / "val-city" / "poses.txt"));
  EXPECT_EQ(dsc::shipped_data_dir(), root / "data");
}

TEST(Resources, EnvironmentComesBeforeThePrefix) {
  {
    ScopedEnv data("DSC_DATA", nullptr), model("DSC_MODEL", nullptr);
    EXPECT_EQ(dsc::data_dir(), dsc::shipped_data_dir());
    EXPECT_EQ(dsc::model_path(), dsc::shipped_resource_dir() / "models" / "dsc-default.dscm");
    EXPECT_EQ(dsc::model_path("other.pt"), dsc::shipped_resource_dir() / "models" / "other.pt");
  }
  {
    ScopedEnv data("DSC_DATA", "/some/data"), model("DSC_MODEL", "/some/model.pt");
    EXPECT_EQ(dsc::data_dir(), "/some/data");
    EXPECT_EQ(dsc::model_path(), "/some/model.pt");
    EXPECT_NE(dsc::shipped_data_dir(), "/some/data");  // what ships is not overridden
  }
  {
    ScopedEnv data("DSC_DATA", ""), model("DSC_MODEL", "");  // empty = unset
    EXPECT_EQ(dsc::data_dir(), dsc::shipped_data_dir());
    EXPECT_EQ(dsc::model_path(), dsc::shipped_resource_dir() / "models" / "dsc-default.dscm");
  }
}

TEST(Resources, SearchDescriptionNamesTheFoldersLookedIn) {
  const auto text = dsc::model_search_description();
  EXPECT_NE(text.find("DSC_MODEL"), std::string::npos);
  for (const auto& r : dsc::resource_search_roots()) EXPECT_NE(text.find((r / "models").string()), std::string::npos);
}

TEST(Resources, AnInstallAProgramNamesIsLookedInLast) {
  const auto before = dsc::resource_search_roots();
  const auto shipped = dsc::shipped_resource_dir();  // the build tree's
  ASSERT_FALSE(shipped.empty());
  const auto install = std::filesystem::temp_directory_path() / "dsc-test-install" / "share" / "dsc";
  EXPECT_TRUE(dsc::add_install_resource_dir(install));
  EXPECT_TRUE(dsc::add_install_resource_dir(install));  // once only
  auto expected = before;
  expected.push_back(install);
  EXPECT_EQ(dsc::resource_search_roots(), expected);
  // The running code's own share/dsc (the build tree's) still comes first.
  EXPECT_EQ(dsc::shipped_resource_dir(), shipped);
  EXPECT_NE(dsc::model_search_description().find((install / "models").string()), std::string::npos);
}

TEST(ShippedData, KittiGroundTruthOfEverySequence) {
  const auto seq = dsc::shipped_data_dir() / "kitti" / "sequences";
  const std::pair<const char*, std::size_t> frames[] = {{"00", 4541}, {"01", 1101}, {"02", 4661}, {"03", 801},
                                                        {"04", 271},  {"05", 2761}, {"06", 1101}, {"07", 1101},
                                                        {"08", 4071}, {"09", 1591}, {"10", 1201}};
  for (const auto& [nn, n] : frames) {
    EXPECT_EQ(count_lines(seq / nn / "poses.txt"), n) << nn;
    EXPECT_EQ(count_lines(seq / nn / "times.txt"), n) << nn;
    // 03 has no calibration file (simulated with 00's Tr).
    EXPECT_EQ(std::filesystem::exists(seq / nn / "calib.txt"), std::string(nn) != "03") << nn;
  }
}

TEST(ShippedData, SscPairListsOfTheProtocol) {
  const auto dir = dsc::shipped_data_dir() / "kitti" / "ssc_pairs" / "neg_100";
  EXPECT_EQ(count_lines(dir / "02.txt"), 170084u);
  EXPECT_EQ(count_lines(dir / "06.txt"), 159378u);
  EXPECT_EQ(count_lines(dir / "07.txt"), 185133u);
  EXPECT_EQ(count_lines(dir / "08.txt"), 201394u);
  // SSC has no neg_100 list of 00 and 05: dsc eval generates them.
  EXPECT_FALSE(std::filesystem::exists(dir / "00.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir / "05.txt"));
}
