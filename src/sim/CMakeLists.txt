add_library(dsc_sim world.cpp sensor.cpp raycaster.cpp simulated_sequence.cpp scan_stats.cpp
  demo_trajectory.cpp bev.cpp realism.cpp)
target_link_libraries(dsc_sim PUBLIC dsc_core PRIVATE embree PkgConfig::CAIRO Threads::Threads)
if(TARGET dsc_io)
  target_link_libraries(dsc_sim PUBLIC dsc_io)
endif()
dsc_warnings(dsc_sim)
