add_library(dsc_core atomic_file.cpp distance.cpp resources.cpp semantic.cpp)
target_include_directories(dsc_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(dsc_core PUBLIC Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
dsc_warnings(dsc_core)
