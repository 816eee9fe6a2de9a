# dsc_pose_graph: pose graphs of odometry + loop edges, Ceres optimisation, g2o / TUM files,
# simulated drift and the absolute trajectory error.
add_library(dsc_pose_graph pose_graph.cpp graph_files.cpp drift.cpp)
target_link_libraries(dsc_pose_graph PUBLIC dsc_core)
if(DSC_WITH_CERES)  # without: optimize_pose_graph throws, pose_graph_optimizer_available() is false
  target_link_libraries(dsc_pose_graph PRIVATE Ceres::ceres)
  target_compile_definitions(dsc_pose_graph PRIVATE DSC_HAVE_CERES=1)
endif()
dsc_warnings(dsc_pose_graph)
