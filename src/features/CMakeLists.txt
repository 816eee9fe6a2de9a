add_library(dsc_features segmentation.cpp features.cpp pointnetvlad_input.cpp)
target_link_libraries(dsc_features PUBLIC dsc_core)
dsc_warnings(dsc_features)
