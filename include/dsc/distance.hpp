#pragma once
// L2 distance between descriptor vectors: the one metric DSC, the database and training share.
#include <cstddef>

namespace dsc {

// Exact squared L2 distance in double precision (four partial sums, so the compiler vectorises it).
double l2_squared(const float* a, const float* b, std::size_t dim) noexcept;

// Exact L2 distance in double precision: sqrt(l2_squared).
double l2_distance(const float* a, const float* b, std::size_t dim) noexcept;

}  // namespace dsc
