// ApproximateIndex in a build without FAISS (DSC_WITH_FAISS=OFF, or FAISS not found): the exact
// Database search is all there is; constructing the index says so.
#include "dsc/database.hpp"
#include "dsc/error.hpp"

namespace dsc {

struct ApproximateIndex::Impl {};

ApproximateIndex::ApproximateIndex(const Database&, ApproximateConfig) {
  throw Error("ApproximateIndex needs FAISS: this dsc was built without it (DSC_WITH_FAISS); use the exact "
              "Database search");
}
ApproximateIndex::~ApproximateIndex() = default;
void ApproximateIndex::sync() {}
std::size_t ApproximateIndex::size() const noexcept { return 0; }
std::vector<Match> ApproximateIndex::query(const float*, std::size_t, double, double) const { return {}; }

}  // namespace dsc
