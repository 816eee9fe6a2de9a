// `open_simulated` and the per-sequence world profiles: with profiles off (or on a sequence
// without one) the source renders exactly the default world and keeps its cache id; with the
// KITTI profile a profiled sequence gets its own world and id. Needs the real trajectories.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "dsc/error.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/io.hpp"
#include "dsc/sim/demo_trajectory.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/sim/simulated_sequence.hpp"
#include "test_data.hpp"

namespace {

using namespace dsc::eval;

bool same_points(const dsc::PointCloud& a, const dsc::PointCloud& b) {
  return a.points.size() == b.points.size() &&
         std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(dsc::Point)) == 0;
}

SimSourceOptions options(const std::string& profile) {
  SimSourceOptions o;
  o.root = dsc::test::shared_data() / "kitti" / "sequences";
  o.world_profile = profile;
  return o;
}

const dsc::sim::WorldConfig& world_of(const OpenedSource& s) {
  const auto* sim = dynamic_cast<const dsc::sim::SimulatedSequence*>(s.source.get());
  if (!sim) throw dsc::Error("not a simulated source");
  return sim->world().config();
}

TEST(SimSource, ProfilesOffRenderTheDefaultWorld) {
  DSC_REQUIRE_SHARED_DATA();
  const auto off = open_simulated("05", options("none"));
  const dsc::sim::SimulatedSequence direct(dsc::io::read_trajectory(options("none").root / "05"),
                                           dsc::sim::WorldConfig{}, dsc::sim::SensorConfig::hdl64e(), 0, "ref");
  EXPECT_TRUE(same_points(off.source->frame(0), direct.frame(0)));
  EXPECT_EQ(world_of(off).setback_jitter, dsc::sim::WorldConfig{}.setback_jitter);
  EXPECT_EQ(off.id.find("-w"), std::string::npos) << off.id;

  const auto on = open_simulated("05", options("kitti"));
  EXPECT_EQ(world_of(on).setback_jitter, 3.0);
  EXPECT_EQ(world_of(on).variety, 32);
  EXPECT_NE(on.id, off.id);
  EXPECT_NE(on.id.find("-w"), std::string::npos) << on.id << ": the profile is named in the id";
  EXPECT_FALSE(same_points(on.source->frame(0), off.source->frame(0)));
}

TEST(SimSource, UnprofiledSequenceIsTheSameEitherWay) {
  DSC_REQUIRE_SHARED_DATA();
  const auto on = open_simulated("00", options("kitti")), off = open_simulated("00", options("none"));
  EXPECT_EQ(on.id, off.id);  // descriptor caches of 00 (and the training sequences) stay valid
  EXPECT_TRUE(same_points(on.source->frame(3), off.source->frame(3)));
}

TEST(SimSource, FolderWithoutCalibUsesKittiTr) {
  DSC_REQUIRE_SHARED_DATA();
  // The shared 03 has no calib.txt: Tr = identity would stand the path on end.
  const auto root = options("kitti").root;
  ASSERT_FALSE(std::filesystem::exists(root / "03" / "calib.txt"));
  const auto s03 = open_simulated("03", options("kitti"));
  EXPECT_NE(s03.id.find("-kittiTr-"), std::string::npos) << s03.id;
  EXPECT_TRUE(s03.source->trajectory().Tr.isApprox(dsc::sim::kitti_tr(), 0.0));
  // The LiDAR moves in the horizontal plane: over 200 frames the height changes far less than
  // the distance driven (with Tr = identity camera z, forward, becomes the height).
  const auto& t = s03.source->trajectory();
  const Eigen::Vector3d a = t.lidar_pose(0).block<3, 1>(0, 3), b = t.lidar_pose(200).block<3, 1>(0, 3);
  EXPECT_GT((b - a).head<2>().norm(), 50.0);
  EXPECT_LT(std::abs(b.z() - a.z()), 5.0);
  // A folder with calib.txt keeps its own Tr and its id.
  const auto s00 = open_simulated("00", options("kitti"));
  EXPECT_EQ(s00.id.find("kittiTr"), std::string::npos) << s00.id;
  EXPECT_TRUE(s00.source->trajectory().Tr.isApprox(dsc::io::read_trajectory(root / "00").Tr, 0.0));
}

TEST(SimSource, RandomProfileIsTheSeedsOwnWorld) {
  DSC_REQUIRE_SHARED_DATA();
  SimSourceOptions o = options("random");
  o.seed = 5;
  const auto r5 = open_simulated("04", o);
  const auto drawn = dsc::sim::apply_world_profile(dsc::sim::randomized_world_profile(5, "04"));
  for (const auto& k : dsc::sim::world_knob_names())
    EXPECT_EQ(dsc::sim::world_knob(world_of(r5), k), dsc::sim::world_knob(drawn, k)) << k;
  EXPECT_NE(r5.id.find("-w"), std::string::npos) << r5.id << ": the drawn profile is named in the id";
  o.world_profile = "none";
  EXPECT_NE(open_simulated("04", o).id, r5.id);
  o.world_profile = "random";
  o.seed = 6;
  EXPECT_NE(open_simulated("04", o).id.substr(r5.id.size() - 8), r5.id.substr(r5.id.size() - 8))
      << "another seed draws another profile";
}

TEST(SimSource, BuiltInTrajectoriesNeedNoRoot) {
  // val-city ships in the source tree's data/: a root without it falls back there, with the
  // same id and frames as naming data/ explicitly. A name in neither is an error.
  SimSourceOptions o;
  o.root = std::filesystem::temp_directory_path() / "dsc-no-such-root";
  o.seed = 2;
  const OpenedSource fallback = open_simulated("val-city", o);
  o.root = builtin_data();
  const OpenedSource named = open_simulated("val-city", o);
  EXPECT_EQ(fallback.id, named.id);
  EXPECT_EQ(fallback.source->size(), 3230u);
  EXPECT_TRUE(same_points(fallback.source->frame(100), named.source->frame(100)));
  EXPECT_THROW(open_simulated("no-such-drive", o), dsc::Error);
}

TEST(SimSource, UnknownProfileIsAnError) {
  DSC_REQUIRE_SHARED_DATA();
  EXPECT_THROW(open_simulated("00", options("kitty")), dsc::Error);
}

}  // namespace
