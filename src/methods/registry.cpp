#include "dsc/method_registry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/resources.hpp"
#include "dsc/semantic.hpp"
#include "dsc/splitmix64.hpp"
#ifdef DSC_HAVE_BASELINES
#include "dsc/baselines.hpp"
#endif
#ifdef DSC_HAVE_MODEL
#include "dsc/dsc_method.hpp"
#include "dsc/locus.hpp"
#include "dsc/pointnetvlad.hpp"
#include "dsc/sgpr.hpp"
#include "dsc/overlapnet.hpp"
#endif

namespace dsc {

namespace {

// A fixed synthetic scan: ground ring, walls of a street canyon, a few poles, seeded jitter; each
// point labelled with its SemanticKITTI class (road, building, pole) for the semantic methods.
PointCloud probe_cloud() {
  PointCloud c;
  SplitMix64 rng(12345);
  auto jitter = [&] { return static_cast<float>((rng.uniform() - 0.5) * 0.05); };
  for (int i = 0; i < 3000; ++i) {  // ground
    const double a = 2 * M_PI * rng.uniform(), r = 3 + 40 * rng.uniform();
    c.points.push_back({static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), -1.73f + jitter(), 0.1f});
  }
  for (int i = 0; i < 3000; ++i) {  // two walls at y = +-8 m, x in [-30, 30], up to 6 m
    const float x = static_cast<float>(-30 + 60 * rng.uniform());
    const float z = static_cast<float>(-1.73 + 7.5 * rng.uniform());
    c.points.push_back({x, (i % 2 ? 8.f : -8.f) + jitter(), z, 0.4f});
  }
  for (int p = 0; p < 6; ++p) {  // poles
    for (int i = 0; i < 80; ++i)
      c.points.push_back({static_cast<float>(-20 + 8 * p) + jitter(), 5.5f + jitter(),
                          static_cast<float>(-1.73 + 0.1 * i), 0.7f});
  }
  for (int i = 0; i < 800; ++i) {  // a box-shaped building corner
    c.points.push_back({static_cast<float>(12 + 6 * rng.uniform()), -12.f + jitter(),
                        static_cast<float>(-1.73 + 9 * rng.uniform()), 0.3f});
  }
  c.labels.assign(c.points.size(), semantic::kBuilding);
  std::fill(c.labels.begin(), c.labels.begin() + 3000, semantic::kRoad);
  std::fill(c.labels.begin() + 6000, c.labels.begin() + 6480, semantic::kPole);
  return c;
}

}  // namespace

std::filesystem::path default_model_path() {
#ifdef DSC_HAVE_MODEL
  return DscMethod::default_model_path();
#else
  return model_path("dsc-default.dscm");
#endif
}

std::vector<std::string> available_methods() {
  std::vector<std::string> names;
#ifdef DSC_HAVE_MODEL
  names.push_back("dsc");
#endif
#ifdef DSC_HAVE_BASELINES
  for (const char* n : {"sc", "isc", "m2dp", "iris", "ssc", "ssc-nicp"}) names.push_back(n);
#endif
#ifdef DSC_HAVE_MODEL
  names.push_back("pointnetvlad");
  names.push_back("locus-sp");
  names.push_back("locus");
  names.push_back("sgpr");
  names.push_back("overlapnet");
#endif
  return names;
}

std::filesystem::path locus_model_path(const MethodOptions& options) {
  if (!options.locus_model.empty()) return options.locus_model;
#ifdef DSC_HAVE_MODEL
  return locus::LocusMethod::default_model_path();
#else
  return model_path("locus.dscm");
#endif
}

std::filesystem::path sgpr_model_path(const MethodOptions& options) {
  if (!options.sgpr_model.empty()) return options.sgpr_model;
#ifdef DSC_HAVE_MODEL
  return sgpr::SgprMethod::default_model_path();
#else
  return model_path("sgpr.dscm");
#endif
}

std::filesystem::path overlapnet_model_path(const MethodOptions& options) {
  if (!options.overlapnet_model.empty()) return options.overlapnet_model;
#ifdef DSC_HAVE_MODEL
  return overlapnet::OverlapNetMethod::default_model_path();
#else
  return model_path("overlapnet.dscm");
#endif
}

std::filesystem::path pointnetvlad_model_path(const MethodOptions& options) {
  if (!options.pointnetvlad_model.empty()) return options.pointnetvlad_model;
#ifdef DSC_HAVE_MODEL
  return PointNetVladMethod::default_model_path();
#else
  return model_path("pointnetvlad.dscm");
#endif
}

// "dsc-canon" / "dsc-nocanon" (any DSC name with that suffix): the canonical heading forced on /
// off; 0 = as the model file says.
int dsc_canonical_override(std::string& name) {
  for (const auto& [suffix, v] : {std::pair<std::string, int>{"-canon", 1}, {"-nocanon", -1}})
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      name.resize(name.size() - suffix.size());
      return v;
    }
  return 0;
}

// "-sigP" / "-nosig" (after any canonical suffix is stripped): the yaw signatures weighed into
// the similarity with w = P / 100 (P from 1 to 100 x NetworkConfig::kMaxSignatureWeight), or not
// at all, whatever the model file says (DscMethod::with_signature_weight). Strips the suffix and
// returns P (0 for "-nosig"); -1 when there is none, -2 when it is malformed.
int dsc_signature_override(std::string& name) {
  const std::string no = "-nosig";
  if (name.size() > no.size() && name.compare(name.size() - no.size(), no.size(), no) == 0) {
    name.resize(name.size() - no.size());
    return 0;
  }
  const auto at = name.rfind("-sig");
  if (at == std::string::npos || at == 0) return -1;
  const std::string p = name.substr(at + 4);
  if (p.empty() || p.size() > 4 || p[0] == '0' || p.find_first_not_of("0123456789") != std::string::npos) return -2;
  const int v = std::stoi(p);
  if (v > 1000) return -2;  // 100 x NetworkConfig::kMaxSignatureWeight (this file builds without the model)
  name.resize(at);
  return v;
}

int dsc_yaw_hypotheses(const std::string& full_name) {
  std::string name = full_name;
  dsc_canonical_override(name);
  if (dsc_signature_override(name) == -2) return 0;
  if (name == "dsc") return 1;
  const std::string prefix = "dsc-yaw";
  if (name.rfind(prefix, 0) != 0) return 0;
  const std::string n = name.substr(prefix.size());
  if (n.empty() || n.size() > 3 || n[0] == '0' || n.find_first_not_of("0123456789") != std::string::npos) return 0;
  const int v = std::stoi(n);
  return v >= 2 && v <= 360 ? v : 0;
}

MethodPtr make_method(const std::string& name, const MethodOptions& options) {
  if (const int hypotheses = dsc_yaw_hypotheses(name); hypotheses > 0) {
#ifdef DSC_HAVE_MODEL
    std::string base = name;
    const int canonical = dsc_canonical_override(base);
    const int signature = dsc_signature_override(base);
    const auto load = [&] {
      if (options.random_init_seed) return DscMethod::random_init(*options.random_init_seed);
      const auto path = options.model.empty() ? default_model_path() : options.model;
      if (!std::filesystem::exists(path))
        throw file_error(path.string(), "DSC model not found (" + model_search_description() +
                                            "; or train one with `dsc train`, or use --random-init SEED for an "
                                            "untrained network)");
      return DscMethod::load(path);
    };
    DscMethod m = load().with_yaw_hypotheses(hypotheses);
    if (canonical != 0) m = m.with_canonical_heading(canonical > 0);
    if (signature >= 0) m = m.with_signature_weight(signature / 100.0);
    return std::make_shared<DscMethod>(m);
#else
    (void)options;
    throw Error("method '" + name + "' is not available in this build (src/model was not built)");
#endif
  }
  if (name == "pointnetvlad") {
#ifdef DSC_HAVE_MODEL
    if (options.random_init_seed) return std::make_shared<PointNetVladMethod>(PointNetVladMethod::random_init(*options.random_init_seed));
    const auto path = pointnetvlad_model_path(options);
    if (!std::filesystem::exists(path))
      throw file_error(path.string(), "PointNetVLAD model not found (--pointnetvlad-model FILE, "
                                      "$DSC_POINTNETVLAD_MODEL or models/pointnetvlad.dscm; or train one with "
                                      "`dsc train --recipe models/pointnetvlad.recipe.json`)");
    return std::make_shared<PointNetVladMethod>(PointNetVladMethod::load(path));
#else
    throw Error("method 'pointnetvlad' is not available in this build (src/model was not built)");
#endif
  }
  if (name == "locus-sp" || name == "locus") {  // Locus-SP and Locus share the segment network
#ifdef DSC_HAVE_MODEL
    const auto segments = [&] {
      if (options.random_init_seed) return locus::LocusMethod::random_init(*options.random_init_seed);
      const auto path = locus_model_path(options);
      if (!std::filesystem::exists(path))
        throw file_error(path.string(), "Locus model not found ($DSC_LOCUS_MODEL or models/locus.dscm; or train "
                                        "one with `dsc train-locus`)");
      return locus::LocusMethod::load(path);
    };
    if (name == "locus") return std::make_shared<locus::LocusTemporalMethod>(segments());
    return std::make_shared<locus::LocusMethod>(segments());
#else
    throw Error("method '" + name + "' is not available in this build (src/model was not built)");
#endif
  }
  if (name == "sgpr") {
#ifdef DSC_HAVE_MODEL
    if (options.random_init_seed)
      return std::make_shared<sgpr::SgprMethod>(sgpr::SgprMethod::random_init(*options.random_init_seed));
    const auto path = sgpr_model_path(options);
    if (!std::filesystem::exists(path))
      throw file_error(path.string(), "SGPR model not found ($DSC_SGPR_MODEL or models/sgpr.dscm; or train one with "
                                      "`dsc train-sgpr`)");
    return std::make_shared<sgpr::SgprMethod>(sgpr::SgprMethod::load(path));
#else
    throw Error("method 'sgpr' is not available in this build (src/model was not built)");
#endif
  }
  if (name == "overlapnet") {
#ifdef DSC_HAVE_MODEL
    if (options.random_init_seed)
      return std::make_shared<overlapnet::OverlapNetMethod>(
          overlapnet::OverlapNetMethod::random_init(*options.random_init_seed));
    const auto path = overlapnet_model_path(options);
    if (!std::filesystem::exists(path))
      throw file_error(path.string(), "OverlapNet model not found ($DSC_OVERLAPNET_MODEL or models/overlapnet.dscm; or "
                                      "train one with `dsc train-overlapnet`)");
    return std::make_shared<overlapnet::OverlapNetMethod>(overlapnet::OverlapNetMethod::load(path));
#else
    throw Error("method 'overlapnet' is not available in this build (src/model was not built)");
#endif
  }
  const auto avail = available_methods();
  if (std::find(avail.begin(), avail.end(), name) == avail.end()) {
    std::string list;
    for (const auto& a : avail) list += (list.empty() ? "" : ", ") + a;
    throw Error("unknown method '" + name + "' (available: " + (list.empty() ? "none" : list) + ")");
  }
#ifdef DSC_HAVE_BASELINES
  return make_baseline(name);
#else
  throw Error("unknown method '" + name + "'");
#endif
}

std::string method_fingerprint(const Method& method, const std::string& made_from) {
  // A method that reads previous frames is probed with two: the probe 1 m and 2 m behind.
  std::vector<PastFrame> past;
  for (int n = 1; n <= std::min(method.past_frames(), 2); ++n) {
    PastFrame p{probe_cloud(), Eigen::Matrix4d::Identity()};
    p.pose(0, 3) = -1.0 * n;
    for (auto& q : p.cloud.points) q.x += static_cast<float>(n);
    past.push_back(std::move(p));
  }
  const Descriptor d = method.past_frames() > 0 ? method.describe_with_past(probe_cloud(), past)
                                                : method.describe(probe_cloud());
  std::ostringstream s;
  s << method.name() << '|' << made_from << '|' << d.rows << 'x' << d.cols << '|';
  s.write(reinterpret_cast<const char*>(d.values.data()), static_cast<std::streamsize>(d.values.size() * sizeof(float)));
  s.write(reinterpret_cast<const char*>(d.key.data()), static_cast<std::streamsize>(d.key.size() * sizeof(float)));
  s.write(reinterpret_cast<const char*>(d.aux.data()), static_cast<std::streamsize>(d.aux.size() * sizeof(float)));
  return hex16(fnv1a(s.str()));
}

std::string method_origin(const std::string& name, const MethodOptions& options) {
  if (name == "pointnetvlad")
    return options.random_init_seed ? "random-init " + std::to_string(*options.random_init_seed) + " (UNTRAINED)"
                                    : "model " + pointnetvlad_model_path(options).string();
  if (name == "locus-sp" || name == "locus")
    return options.random_init_seed ? "random-init " + std::to_string(*options.random_init_seed) + " (UNTRAINED)"
                                    : "model " + locus_model_path(options).string();
  if (name == "sgpr")
    return options.random_init_seed ? "random-init " + std::to_string(*options.random_init_seed) + " (UNTRAINED)"
                                    : "model " + sgpr_model_path(options).string();
  if (name == "overlapnet")
    return options.random_init_seed ? "random-init " + std::to_string(*options.random_init_seed) + " (UNTRAINED)"
                                    : "model " + overlapnet_model_path(options).string();
  if (dsc_yaw_hypotheses(name) == 0) return "default config";
  if (options.random_init_seed) return "random-init " + std::to_string(*options.random_init_seed) + " (UNTRAINED)";
  return "model " + (options.model.empty() ? default_model_path() : options.model).string();
}

std::string method_made_from(const std::string& name, const MethodOptions& options) {
  if (name == "pointnetvlad" || name == "locus-sp" || name == "locus" || name == "sgpr" || name == "overlapnet")
    return options.random_init_seed ? "random-init " + std::to_string(*options.random_init_seed)
                                    : "model " + hex16(fnv1a(read_file(name.rfind("locus", 0) == 0 ? locus_model_path(options)
                                                                       : name == "sgpr"   ? sgpr_model_path(options)
                                                                       : name == "overlapnet" ? overlapnet_model_path(options)
                                                                                          : pointnetvlad_model_path(options))));
  if (dsc_yaw_hypotheses(name) == 0) return "default";
  if (options.random_init_seed) return "random-init " + std::to_string(*options.random_init_seed);
  return "model " + hex16(fnv1a(read_file(options.model.empty() ? default_model_path() : options.model)));
}

std::vector<std::string> parse_method_list(const std::string& list) {
  if (list == "all") {  // every method that reads points alone: SSC and SGPR need per-point labels
    auto names = available_methods();
    for (const char* semantic : {"ssc", "ssc-nicp", "sgpr"})
      names.erase(std::remove(names.begin(), names.end(), std::string(semantic)), names.end());
    // PointNetVLAD and Locus-SP need their own model files and are named explicitly.
    for (const char* learned : {"pointnetvlad", "locus-sp", "locus", "overlapnet"})
      names.erase(std::remove(names.begin(), names.end(), std::string(learned)), names.end());
    return names;
  }
  std::vector<std::string> names;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item.empty()) continue;
    if (std::find(names.begin(), names.end(), item) == names.end()) names.push_back(item);
  }
  if (names.empty()) throw Error("no method named in '" + list + "'");
  return names;
}

}  // namespace dsc
