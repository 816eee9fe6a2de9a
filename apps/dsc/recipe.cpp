#include "recipe.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "dsc/error.hpp"

namespace dsc::cli {

namespace {

using Json = nlohmann::ordered_json;

std::string as_option_value(const Json& v, const std::string& origin, const std::string& key) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) return v.dump();
  if (v.is_array()) {
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : ",") + as_option_value(e, origin, key);
    return s;
  }
  throw file_error(origin, "recipe key '" + key + "': expected a string, number, boolean or list");
}

bool excluded(const RecipeOptions& ro, const std::string& key) {
  return key == "help" || std::find(ro.excluded.begin(), ro.excluded.end(), key) != ro.excluded.end() ||
         ro.aliases.count(key) > 0;
}

CLI::Option* recipe_option(CLI::App& sub, const std::string& origin, const std::string& key, const RecipeOptions& ro) {
  CLI::Option* opt = excluded(ro, key) ? nullptr : sub.get_option_no_throw("--" + key);
  if (!opt)
    throw file_error(origin, "recipe key '" + key + "' is not an option of dsc " + sub.get_name() +
                                 " that a recipe may set (keys are the options without --)");
  return opt;
}

void set_value(CLI::Option* opt, const std::string& origin, const RecipeItem& item) {
  try {
    opt->run_callback_for_default(true);
    opt->default_val(item.value);
  } catch (const CLI::Error& e) {
    throw file_error(origin, "recipe key '" + item.key + "': '" + item.value + "' is not a valid value (" + e.what() +
                                 ")");
  }
}

bool given(const CLI::App& sub, const std::string& key, const RecipeOptions& ro) {
  if (const CLI::Option* o = sub.get_option_no_throw("--" + key); o && o->count() > 0) return true;
  for (const auto& [alias, target] : ro.aliases)
    if (target == key)
      if (const CLI::Option* o = sub.get_option_no_throw("--" + alias); o && o->count() > 0) return true;
  return false;
}

// A command-line value as JSON, typed as the recipe types the key (a number stays a number, a
// string such as "09" a string); a key no recipe names is a number where it is a JSON number.
Json typed(const std::string& s, const Json* like) {
  if (like && like->is_string()) return s;
  if (s == "true" || s == "false") return s == "true";
  const Json j = Json::parse(s, nullptr, false);
  if (!j.is_discarded() && j.is_number()) return j;
  return s;
}

}  // namespace

Recipe parse_recipe(const std::string& text, const std::string& origin) {
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw file_error(origin, "a recipe must be a JSON object");
  Recipe r;
  r.origin = origin;
  for (const auto& [key, value] : j.items()) {
    if (!key.empty() && key[0] == '_') continue;
    const std::string v = as_option_value(value, origin, key);
    r.items.push_back({key, v, value.is_array() ? Json(v).dump() : value.dump()});
  }
  return r;
}

Recipe read_recipe(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw file_error(file.string(), "cannot read the recipe");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_recipe(ss.str(), file.string());
}

void set_recipe_defaults(CLI::App& sub, const Recipe& recipe, const RecipeOptions& ro) {
  for (const auto& item : recipe.items) set_value(recipe_option(sub, recipe.origin, item.key, ro), recipe.origin, item);
}

void apply_recipe(CLI::App& sub, const Recipe& recipe, const RecipeOptions& ro) {
  for (const auto& item : recipe.items) {
    CLI::Option* opt = recipe_option(sub, recipe.origin, item.key, ro);
    if (!given(sub, item.key, ro)) set_value(opt, recipe.origin, item);
  }
}

std::string effective_recipe(const CLI::App& sub, const Recipe& base, const Recipe* file, const RecipeOptions& ro) {
  Json j = Json::object();
  for (const Recipe* r : {&base, file})
    if (r)
      for (const auto& item : r->items) j[item.key] = Json::parse(item.json);
  for (const CLI::Option* opt : sub.get_options()) {
    std::string key = opt->get_single_name();
    if (const auto a = ro.aliases.find(key); a != ro.aliases.end()) key = a->second;
    if (excluded(ro, key) || !given(sub, key, ro)) continue;
    const CLI::Option* primary = sub.get_option_no_throw("--" + key);
    const CLI::Option* source = primary && primary->count() > 0 ? primary : opt;
    if (source->count() == 0) continue;
    if (source->get_expected_min() == 0) {
      j[key] = true;  // a flag
      continue;
    }
    std::string v;
    for (const auto& r : source->results()) v += (v.empty() ? "" : ",") + r;
    j[key] = typed(v, j.contains(key) ? &j[key] : nullptr);
  }
  return j.dump(2) + "\n";
}

}  // namespace dsc::cli
