#pragma once
// The method registry (dsc/method_registry.hpp) as the evaluation uses it: a method by name with
// the fingerprint that keys the descriptor cache.
//
//   dsc::eval::MethodOptions opt;  opt.model = "models/dsc-default.dscm";
//   auto e = dsc::eval::make_method_entry("dsc", opt);   // name + method + fingerprint
#include <string>

#include "dsc/eval/harness.hpp"
#include "dsc/method_registry.hpp"

namespace dsc::eval {

using dsc::available_methods;
using dsc::default_model_path;
using dsc::dsc_yaw_hypotheses;
using dsc::make_method;
using dsc::method_fingerprint;
using dsc::method_origin;
using dsc::MethodOptions;
using dsc::parse_method_list;

// make_method + method_fingerprint(method, method_made_from(name, options)).
MethodEntry make_method_entry(const std::string& name, const MethodOptions& options = {});

}  // namespace dsc::eval
