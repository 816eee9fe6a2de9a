#include "dsc/resources.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <system_error>

namespace dsc {

namespace {

std::filesystem::path env_path(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::filesystem::path(v) : std::filesystem::path();
}

std::filesystem::path canonical_or_empty(const std::filesystem::path& p) {
  std::error_code ec;
  auto c = std::filesystem::canonical(p, ec);
  return ec ? std::filesystem::path() : c;
}

// The file (shared library or executable) that holds this function.
std::filesystem::path this_module() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&this_module), &info) && info.dli_fname && *info.dli_fname)
    return canonical_or_empty(info.dli_fname);
  return {};
}

void add_ancestors(std::vector<std::filesystem::path>& roots, const std::filesystem::path& file) {
  if (file.empty()) return;
  auto dir = file.parent_path();
  for (int up = 0; up < 4 && !dir.empty(); ++up) {
    bool seen = false;
    for (const auto& r : roots) seen = seen || r == dir;
    if (!seen) roots.push_back(dir);
    if (dir == dir.root_path()) break;
    dir = dir.parent_path();
  }
}

// The install folders programs registered (add_install_resource_dir), in order; registering
// may happen on any thread, while others look up.
std::mutex& install_dirs_mutex() {
  static std::mutex m;
  return m;
}
std::vector<std::filesystem::path>& install_dirs() {
  static std::vector<std::filesystem::path> dirs;
  return dirs;
}

}  // namespace

bool add_install_resource_dir(const std::filesystem::path& share_dir) {
  const std::lock_guard<std::mutex> lock(install_dirs_mutex());
  auto& dirs = install_dirs();
  if (!share_dir.empty() && std::find(dirs.begin(), dirs.end(), share_dir) == dirs.end()) dirs.push_back(share_dir);
  return true;
}

std::vector<std::filesystem::path> resource_search_roots() {
  std::vector<std::filesystem::path> roots;
  add_ancestors(roots, this_module());
  add_ancestors(roots, canonical_or_empty("/proc/self/exe"));
  for (auto& r : roots) r = r / "share" / "dsc";
  const std::lock_guard<std::mutex> lock(install_dirs_mutex());
  for (const auto& d : install_dirs())
    if (std::find(roots.begin(), roots.end(), d) == roots.end()) roots.push_back(d);
  return roots;
}

std::filesystem::path shipped_resource_dir() {
  for (const auto& r : resource_search_roots()) {
    std::error_code ec;
    if (std::filesystem::is_directory(r, ec)) return r;
  }
  return {};
}

std::filesystem::path shipped_data_dir() {
  const auto r = shipped_resource_dir();
  return r.empty() ? r : r / "data";
}

std::filesystem::path data_dir() {
  if (auto e = env_path("DSC_DATA"); !e.empty()) return e;
  return shipped_data_dir();
}

std::filesystem::path model_path(const std::string& name) {
  if (auto e = env_path("DSC_MODEL"); !e.empty()) return e;
  if (const auto r = shipped_resource_dir(); !r.empty()) return r / "models" / name;
  const auto roots = resource_search_roots();  // nothing installed: name the first place looked
  return roots.empty() ? std::filesystem::path(name) : roots.front() / "models" / name;
}

namespace {
// `lead` followed by every search root's `sub` folder.
std::string search_description(std::string lead, const char* sub) {
  const auto roots = resource_search_roots();
  for (std::size_t i = 0; i < roots.size(); ++i) lead += (i ? ", " : " ") + (roots[i] / sub).string();
  return lead;
}
}  // namespace

std::string model_search_description() {
  return search_description("pass --model FILE or set DSC_MODEL; the shipped models are looked for in", "models");
}

std::string data_search_description() {
  return search_description("set DSC_DATA; the shipped data is looked for in", "data");
}

}  // namespace dsc
