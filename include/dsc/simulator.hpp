#pragma once
// The LiDAR simulator (src/sim): world description, sensor model, Embree ray caster and the
// SimulatedSequence frame source. See docs/simulator.md.
#include "dsc/sim/demo_trajectory.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/sim/labels.hpp"
#include "dsc/sim/raycaster.hpp"
#include "dsc/sim/realism.hpp"
#include "dsc/sim/revisit_pass.hpp"
#include "dsc/sim/scan_stats.hpp"
#include "dsc/sim/sensor.hpp"
#include "dsc/sim/simulated_sequence.hpp"
#include "dsc/sim/world.hpp"
