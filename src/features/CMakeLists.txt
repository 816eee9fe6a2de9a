add_library(dsc_features segmentation.cpp features.cpp pointnetvlad_input.cpp)
target_link_libraries(dsc_features PUBLIC dsc_core)
# Internal headers (segment_stages.hpp) for the stage benchmark and the tests.
target_include_directories(dsc_features PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
dsc_warnings(dsc_features)
