dsc_add_test(test_pose_graph SOURCES test_pose_graph.cpp LIBS dsc_pose_graph)

# g2o_chi2.py reads the written g2o files as g2o does (Debian's python3 and python3-numpy).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 QUIET COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  target_compile_definitions(test_pose_graph PRIVATE DSC_PYTHON3="${Python3_EXECUTABLE}")
endif()
