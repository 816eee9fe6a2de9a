# The LiDAR simulator: world description, sensor model, Embree ray caster, SimulatedSequence.
add_library(dsc_sim world.cpp sensor.cpp raycaster.cpp simulated_sequence.cpp scan_stats.cpp
  demo_trajectory.cpp bev.cpp realism.cpp kitti_profiles.cpp labels.cpp)
target_link_libraries(dsc_sim PUBLIC dsc_core dsc_io PRIVATE embree PkgConfig::CAIRO Threads::Threads)
dsc_warnings(dsc_sim)
target_sources(dsc_sim PRIVATE revisit_pass.cpp)
