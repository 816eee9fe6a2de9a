// `dsc train` recipes: the plain defaults are models/dsc-default.recipe.json (the shipped
// model's recipe), equal to the documented command of models/dsc-default.md; a --recipe file
// sets options, the command line wins over it, and a bad recipe is exit code 2 naming the file.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "test_data.hpp"

namespace {

using Json = nlohmann::json;

using dsc::test::CliRun;

CliRun dsc_train(const std::string& args) { return dsc::test::run_dsc("train " + args); }

Json recipe_file() {
  std::ifstream in(dsc::test::source_dir() / "models" / "dsc-default.recipe.json");
  Json j = Json::parse(in);
  for (auto it = j.begin(); it != j.end();)
    it = it.key()[0] == '_' ? j.erase(it) : std::next(it);
  return j;
}

Json printed(const std::string& args) {
  const CliRun r = dsc_train(args + " --print-recipe");
  EXPECT_EQ(r.code, 0) << r.out;
  return Json::parse(r.out, nullptr, false);
}

std::string write(const std::string& name, const std::string& text) {
  const auto p = dsc::test::temp_dir("train_cli_" + name) / "recipe.json";
  std::ofstream(p) << text;
  return p.string();
}

TEST(TrainCli, PlainDefaultsAreTheShippedRecipe) {
  EXPECT_EQ(printed(""), recipe_file());
  EXPECT_EQ(printed("--recipe '" + (dsc::test::source_dir() / "models" / "dsc-default.recipe.json").string() + "'"),
            recipe_file());
}

TEST(TrainCli, TheDocumentedCommandIsTheDefaultRecipe) {
  // models/dsc-default.md's command (less --out, and --cache / --val-sim-root, which are where
  // files are, not how the model is trained).
  Json j = printed(
      "--train 01,03,04,09,10 --sim-seed 1,3,4 --randomized-seed 5,6,7 "
      "--sensor hdl64e,vlp16,os1-64,hdl64e,random,random --revisit-passes 2 --positive-min-time 30 "
      "--val val-city --val-seed 2 --epochs 40 --tuples-per-epoch 1024 --batch 4 --lr 6e-4 --final-lr 0.05 "
      "--yaw-prob 1 --yaw-max 180 --occlusion-prob 0.5 --mining-pool 2048 --seed 7 --threads 2 --time-budget 3300 "
      "--edge-frame polar --positive farthest --layout 24x12 --layout-width 8 --layout-readout fourier-phase "
      "--near-negatives 3 --near-negative-max 30 --max-height-unit 4 --max-height-elevation 2 --signature-weight 0.5");
  const Json want = recipe_file();
  for (const auto& [k, v] : want.items()) {
    ASSERT_TRUE(j.contains(k)) << k;
    if (v.is_number()) EXPECT_DOUBLE_EQ(j[k].get<double>(), v.get<double>()) << k;
    else EXPECT_EQ(j[k], v) << k;
  }
  EXPECT_EQ(j.size(), want.size());
}

TEST(TrainCli, ARecipeSetsOptionsAndTheCommandLineWins) {
  const std::string f = write("set", R"({"_what": "a comment", "epochs": 3, "layout": "8x6", "train-seed": 1,
                                        "sim-seed": [1, 3, 4]})");
  Json j = printed("--recipe '" + f + "'");
  EXPECT_EQ(j["epochs"], 3);
  EXPECT_EQ(j["layout"], "8x6");
  EXPECT_EQ(j["sim-seed"], "1,3,4");
  EXPECT_EQ(j["train-seed"], 1);
  EXPECT_EQ(j["mining-pool"], recipe_file()["mining-pool"]);  // untouched: the default
  j = printed("--recipe '" + f + "' --epochs 5 --seed 9 --twin-passes 1");
  EXPECT_EQ(j["epochs"], 5);
  EXPECT_EQ(j["train-seed"], 9);  // the older spelling counts as the option
  EXPECT_EQ(j["twin-passes"], 1);
  EXPECT_EQ(j["layout"], "8x6");
}

TEST(TrainCli, BadRecipesExitTwoNamingTheFile) {
  for (const auto& [name, text, what] : std::vector<std::array<std::string, 3>>{
           {"unknown", R"({"epoch": 3})", "'epoch'"},
           {"excluded", R"({"out": "x"})", "'out'"},
           {"value", R"({"epochs": "many"})", "'epochs'"},
           {"object", R"({"epochs": {"n": 3}})", "'epochs'"},
           {"notjson", "epochs = 3", "JSON object"}}) {
    const std::string f = write(name, text);
    const CliRun r = dsc_train("--recipe '" + f + "' --print-recipe");
    EXPECT_EQ(r.code, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find(f), std::string::npos) << name << ": " << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << name << ": " << r.out;
  }
  const CliRun r = dsc_train("--recipe /nonexistent/recipe.json --print-recipe");
  EXPECT_EQ(r.code, 2) << r.out;
}

TEST(TrainCli, HelpShowsTheRecipesDefaults) {
  const CliRun r = dsc_train("--help");
  EXPECT_EQ(r.code, 0);
  std::istringstream lines(r.out);
  std::string line, layout;
  while (std::getline(lines, line))
    if (line.find("--layout ") != std::string::npos) layout = line;
  EXPECT_NE(layout.find("24x12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--train-seed"), std::string::npos);
  EXPECT_EQ(r.out.find("--seed "), std::string::npos);  // the older spelling is hidden
}

}  // namespace
