#pragma once
// Recipes: a sub-command's options as a JSON object, `{"epochs": 40, "sim-seed": "1,3", ...}`,
// each key an option's name without its leading "--" (the same vocabulary as the command line,
// so a new option is a new key with no other change). Keys starting with '_' are comments; a
// list value is joined with commas. `dsc train --recipe FILE` reads one; dsc train's defaults
// are the shipped model's recipe (models/dsc-default.recipe.json, built in).
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace dsc::cli {

struct RecipeItem {
  std::string key;    // option name without "--"
  std::string value;  // as the command line would give it
  std::string json;   // the JSON value as written (for printing)
};
struct Recipe {
  std::string origin;  // the file, for error messages
  std::vector<RecipeItem> items;
};

// Throws dsc::Error naming `origin` for text that is not a JSON object of scalars and lists.
Recipe parse_recipe(const std::string& text, const std::string& origin);
Recipe read_recipe(const std::filesystem::path& file);

// The options a recipe may set: every option of `sub` but help, the `excluded` ones and hidden
// aliases. `aliases` maps an older spelling to the option it stands for ("seed" -> "train-seed").
struct RecipeOptions {
  std::vector<std::string> excluded;
  std::map<std::string, std::string> aliases;
};

// Makes each item the option's default (shown by --help). Unknown or excluded keys and values
// the option rejects are a dsc::Error naming the origin and the key.
void set_recipe_defaults(CLI::App& sub, const Recipe& recipe, const RecipeOptions& ro);
// Sets each item on the options the command line did not give (directly or by an alias).
void apply_recipe(CLI::App& sub, const Recipe& recipe, const RecipeOptions& ro);
// The recipe in effect as JSON: `base`'s items, then `file`'s (may be null), then every option
// given on the command line, in that order of precedence.
std::string effective_recipe(const CLI::App& sub, const Recipe& base, const Recipe* file, const RecipeOptions& ro);

}  // namespace dsc::cli
