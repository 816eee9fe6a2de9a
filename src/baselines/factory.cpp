// The baselines by name.
#include <memory>
#include <string>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"

namespace dsc {

MethodPtr make_baseline(const std::string& name) {
  if (name == "sc") return std::make_shared<ScanContext>();
  if (name == "isc") return std::make_shared<IntensityScanContext>();
  if (name == "m2dp") return std::make_shared<M2dp>();
  if (name == "iris") return std::make_shared<LidarIris>();
  if (name == "ssc") return std::make_shared<SemanticScanContext>();
  if (name == "ssc-nicp") {
    SemanticScanContextConfig no_icp;
    no_icp.pre_align = false;
    return std::make_shared<SemanticScanContext>(no_icp);
  }
  throw Error("unknown baseline method '" + name + "' (known: sc, isc, m2dp, iris, ssc, ssc-nicp)");
}

}  // namespace dsc
