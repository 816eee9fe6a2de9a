#pragma once
// SemanticKITTI classes: the raw ids of a .label file (low 16 bits of each uint32 record) and
// SemanticKITTI's own "learning map" onto its 19 evaluation classes (+ 0 = ignored), as in
// semantic-kitti.yaml (moving-* mapped to their static class, outlier / other-structure /
// other-object / unlabeled to 0). PointCloud::labels holds raw ids.
#include <cstdint>

namespace dsc::semantic {

// Raw SemanticKITTI ids (the ones the simulator writes and the methods look at).
enum RawClass : std::uint16_t {
  kUnlabeled = 0, kOutlier = 1,
  kCar = 10, kBicycle = 11, kBus = 13, kMotorcycle = 15, kOnRails = 16, kTruck = 18, kOtherVehicle = 20,
  kPerson = 30, kBicyclist = 31, kMotorcyclist = 32,
  kRoad = 40, kParking = 44, kSidewalk = 48, kOtherGround = 49,
  kBuilding = 50, kFence = 51, kOtherStructure = 52, kLaneMarking = 60,
  kVegetation = 70, kTrunk = 71, kTerrain = 72, kPole = 80, kTrafficSign = 81, kOtherObject = 99,
  kMovingCar = 252,
};

// The 19 evaluation classes (learning map targets), 0 = ignored.
enum TrainClass : std::uint8_t {
  kIgnored = 0, kTCar = 1, kTBicycle = 2, kTMotorcycle = 3, kTTruck = 4, kTOtherVehicle = 5,
  kTPerson = 6, kTBicyclist = 7, kTMotorcyclist = 8, kTRoad = 9, kTParking = 10, kTSidewalk = 11,
  kTOtherGround = 12, kTBuilding = 13, kTFence = 14, kTVegetation = 15, kTTrunk = 16, kTTerrain = 17,
  kTPole = 18, kTTrafficSign = 19, kTrainClasses = 20,
};

// SemanticKITTI's learning map: raw id -> evaluation class (unknown ids -> 0).
std::uint8_t train_class(std::uint16_t raw) noexcept;
// The raw id each evaluation class stands for (SemanticKITTI's learning_map_inv; 0 -> 0).
std::uint16_t raw_class(std::uint8_t train) noexcept;
// SemanticKITTI's name of a raw id ("road", "traffic-sign", ...; "unknown" for others).
const char* class_name(std::uint16_t raw) noexcept;

}  // namespace dsc::semantic
