#pragma once
// Methods by name: the registry behind `dsc loop`, `dsc eval` and a library user, with the
// fingerprint that keys descriptor caches. Lives beside the Method interface (dsc/method.hpp) in
// dsc_methods, which links the DSC model and the baselines and nothing of the evaluation.
//
//   dsc::MethodOptions opt;  opt.model = "models/dsc-default.dscm";
//   dsc::MethodPtr m = dsc::make_method("sc", opt);
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dsc/method.hpp"

namespace dsc {

struct MethodOptions {
  // DSC: the model file. Empty: default_model_path() when it exists; otherwise random_init_seed
  // must be set (an untrained network: only good for testing the pipeline).
  std::filesystem::path model;
  std::optional<std::uint64_t> random_init_seed;  // DSC: random weights from this seed, ignores model
  // PointNetVLAD ("pointnetvlad"): its model file. Empty: PointNetVladMethod::default_model_path().
  // random_init_seed applies to it too (builds with LibTorch only).
  std::filesystem::path pointnetvlad_model;
  // Locus-SP ("locus-sp"): its model file. Empty: locus::LocusMethod::default_model_path().
  std::filesystem::path locus_model;
  // SGPR ("sgpr"): its model file. Empty: sgpr::SgprMethod::default_model_path().
  std::filesystem::path sgpr_model;
  // OverlapNet ("overlapnet"): its model file. Empty: overlapnet::OverlapNetMethod::default_model_path().
  std::filesystem::path overlapnet_model;
};

// The PointNetVLAD model make_method("pointnetvlad", options) reads.
std::filesystem::path pointnetvlad_model_path(const MethodOptions& options);
// The Locus-SP model make_method("locus-sp", options) reads.
std::filesystem::path locus_model_path(const MethodOptions& options);
// The SGPR model make_method("sgpr", options) reads.
std::filesystem::path sgpr_model_path(const MethodOptions& options);
std::filesystem::path overlapnet_model_path(const MethodOptions& options);

// The shipped model: dsc::model_path("dsc-default.dscm") ($DSC_MODEL, else share/dsc/models of the
// install prefix or build tree; dsc/resources.hpp).
std::filesystem::path default_model_path();

// Names this build can make: "dsc" (when the model library is built), "sc", "isc", "m2dp", "iris",
// "ssc", "ssc-nicp" (when the baselines are built), "pointnetvlad", "locus-sp", "sgpr" (with the
// model library).
std::vector<std::string> available_methods();

// "dsc" -> 1, "dsc-yawN" (DSC with N = 2..360 yaw hypotheses, DscMethod::with_yaw_hypotheses)
// -> N, any other name -> 0.
int dsc_yaw_hypotheses(const std::string& name);

// make_method also makes "dsc-yawN". Throws dsc::Error (BadInput) for an unknown or unavailable
// name, or a DSC model that is missing.
MethodPtr make_method(const std::string& name, const MethodOptions& options = {});

// A hash of the method name, what it was made from and its descriptor of a fixed synthetic probe
// scan, so a change of configuration or code that changes descriptors changes the fingerprint.
std::string method_fingerprint(const Method& method, const std::string& made_from);
// What `name` was made from, for method_fingerprint: "default", "random-init SEED" or
// "model <hash of the model file's bytes>".
std::string method_made_from(const std::string& name, const MethodOptions& options);

// Where the DSC method came from, for printing next to tables: "model FILE" / "random-init SEED".
std::string method_origin(const std::string& name, const MethodOptions& options);

// Comma-separated list -> names ("dsc,sc" -> {"dsc", "sc"}); "all" -> available_methods() less
// "ssc", "ssc-nicp" and "sgpr", which need labelled scans, and "pointnetvlad" and "locus-sp", which are
// named explicitly.
std::vector<std::string> parse_method_list(const std::string& list);

}  // namespace dsc
