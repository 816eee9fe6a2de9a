#include "dsc/semantic.hpp"

namespace dsc::semantic {

std::uint8_t train_class(std::uint16_t raw) noexcept {
  switch (raw) {
    case kCar: case kMovingCar: return kTCar;
    case kBicycle: return kTBicycle;
    case kMotorcycle: return kTMotorcycle;
    case kTruck: case 258: return kTTruck;  // 25x: moving-* ids
    case kBus: case kOnRails: case kOtherVehicle: case 256: case 257: case 259: return kTOtherVehicle;
    case kPerson: case 254: return kTPerson;
    case kBicyclist: case 253: return kTBicyclist;
    case kMotorcyclist: case 255: return kTMotorcyclist;
    case kRoad: case kLaneMarking: return kTRoad;
    case kParking: return kTParking;
    case kSidewalk: return kTSidewalk;
    case kOtherGround: return kTOtherGround;
    case kBuilding: return kTBuilding;
    case kFence: return kTFence;
    case kVegetation: return kTVegetation;
    case kTrunk: return kTTrunk;
    case kTerrain: return kTTerrain;
    case kPole: return kTPole;
    case kTrafficSign: return kTTrafficSign;
    default: return kIgnored;
  }
}

std::uint16_t raw_class(std::uint8_t train) noexcept {
  static constexpr std::uint16_t kInv[kTrainClasses] = {
      kUnlabeled, kCar,     kBicycle,     kMotorcycle, kTruck,  kOtherVehicle, kPerson,
      kBicyclist, kMotorcyclist, kRoad,   kParking,    kSidewalk, kOtherGround, kBuilding,
      kFence,     kVegetation,   kTrunk,  kTerrain,    kPole,    kTrafficSign};
  return train < kTrainClasses ? kInv[train] : static_cast<std::uint16_t>(kUnlabeled);
}

const char* class_name(std::uint16_t raw) noexcept {
  switch (raw) {
    case kUnlabeled: return "unlabeled";
    case kOutlier: return "outlier";
    case kCar: return "car";
    case kBicycle: return "bicycle";
    case kBus: return "bus";
    case kMotorcycle: return "motorcycle";
    case kOnRails: return "on-rails";
    case kTruck: return "truck";
    case kOtherVehicle: return "other-vehicle";
    case kPerson: return "person";
    case kBicyclist: return "bicyclist";
    case kMotorcyclist: return "motorcyclist";
    case kRoad: return "road";
    case kParking: return "parking";
    case kSidewalk: return "sidewalk";
    case kOtherGround: return "other-ground";
    case kBuilding: return "building";
    case kFence: return "fence";
    case kOtherStructure: return "other-structure";
    case kLaneMarking: return "lane-marking";
    case kVegetation: return "vegetation";
    case kTrunk: return "trunk";
    case kTerrain: return "terrain";
    case kPole: return "pole";
    case kTrafficSign: return "traffic-sign";
    case kOtherObject: return "other-object";
    case kMovingCar: return "moving-car";
    default: return "unknown";
  }
}

}  // namespace dsc::semantic
