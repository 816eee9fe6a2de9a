#pragma once
// The evaluation's seeded generator: dsc::SplitMix64 (dsc/splitmix64.hpp).
#include "dsc/splitmix64.hpp"

namespace dsc::eval {
using dsc::SplitMix64;
using dsc::splitmix64;
}  // namespace dsc::eval
