add_library(dsc_core atomic_file.cpp distance.cpp)
target_include_directories(dsc_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(dsc_core PUBLIC Eigen3::Eigen)
dsc_warnings(dsc_core)
