#include "dsc/sim/labels.hpp"

#include "dsc/semantic.hpp"

namespace dsc::sim {

std::uint16_t semantic_label(Material material) noexcept {
  using namespace dsc::semantic;
  switch (material) {
    case Material::Road: return kRoad;
    case Material::Sidewalk: case Material::Kerb: return kSidewalk;
    case Material::Grass: return kTerrain;
    case Material::Facade: case Material::Wall: return kBuilding;
    case Material::Fence: return kFence;
    case Material::Vegetation: case Material::Hedge: return kVegetation;
    case Material::Trunk: return kTrunk;
    case Material::Metal: return kPole;
    case Material::Sign: return kTrafficSign;
    case Material::Car: return kCar;
    case Material::Pedestrian: return kPerson;
    case Material::Count: break;
  }
  return kUnlabeled;
}

}  // namespace dsc::sim
