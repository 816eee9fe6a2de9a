#pragma once
// Semantic labels of simulated points: the SemanticKITTI class (raw id, dsc/semantic.hpp) of the
// surface a ray hit. Every point of a rendered scan carries one (PointCloud::labels), and
// `dsc simulate` writes them as labels/%06d.label.
#include <cstdint>

#include "dsc/sim/sensor.hpp"

namespace dsc::sim {

// Road -> road, Sidewalk and Kerb -> sidewalk, Grass -> terrain, Facade and Wall -> building
// (free-standing garden and industrial walls share the Wall material with facades), Fence ->
// fence, Vegetation and Hedge -> vegetation, Trunk -> trunk, Metal (lamp posts, sign posts)
// -> pole, Sign -> traffic-sign, Car -> car (parked and moving), Pedestrian -> person.
std::uint16_t semantic_label(Material material) noexcept;

}  // namespace dsc::sim
