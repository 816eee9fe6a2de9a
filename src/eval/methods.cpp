#include "dsc/eval/methods.hpp"

namespace dsc::eval {

MethodEntry make_method_entry(const std::string& name, const MethodOptions& options) {
  MethodEntry e;
  e.name = name;
  e.method = make_method(name, options);
  e.fingerprint = method_fingerprint(*e.method, method_made_from(name, options));
  return e;
}

}  // namespace dsc::eval
