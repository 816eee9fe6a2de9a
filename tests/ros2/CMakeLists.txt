# dsc_ros2 over loopback DDS only: CYCLONEDDS_URI names cyclonedds-lo.xml (interface lo, no
# multicast), so nothing goes beyond this machine. ros2_loopback.sh runs `dsc ros2` between a
# replaying publisher and a loop subscriber (ros2_peer) and compares with `dsc loop`.
if(NOT TARGET dsc_ros2)
  return()
endif()
set(DSC_ROS2_TEST_ENV "CYCLONEDDS_URI=file://${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-lo.xml")
add_executable(test_ros2 test_ros2.cpp)
target_link_libraries(test_ros2 PRIVATE dsc_test_common dsc_ros2 dsc_ros2_types)  # the IDL types, for other layouts
dsc_warnings(test_ros2)
gtest_discover_tests(test_ros2 DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "${DSC_ROS2_TEST_ENV}")
add_executable(ros2_peer ros2_peer.cpp)
target_link_libraries(ros2_peer PRIVATE dsc_ros2 dsc_sources dsc_pose_graph)
dsc_warnings(ros2_peer)
find_program(DSC_ROS2_PYTHON3 python3)
if(TARGET dsc AND TARGET dsc_sim AND DSC_ROS2_PYTHON3 AND DSC_WITH_OPEN3D AND DSC_WITH_CERES)  # simulated drive, verified loops, pose graph
  add_test(NAME ros2_loopback COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ros2_loopback.sh)
  set_tests_properties(ros2_loopback PROPERTIES TIMEOUT 1200 ENVIRONMENT
    "${DSC_ROS2_TEST_ENV};DSC=$<TARGET_FILE:dsc>;PEER=$<TARGET_FILE:ros2_peer>;PYTHON=${DSC_ROS2_PYTHON3};SHARED=${DSC_SHARED_DATA};HERE=${CMAKE_CURRENT_SOURCE_DIR}")
endif()
