# A program that uses dsc as an installed library:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-consumer && build-consumer/dsc_consumer scan.bin
cmake_minimum_required(VERSION 3.18)
project(dsc_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(dsc 0.1 REQUIRED)
add_executable(dsc_consumer main.cpp)
# dsc::dsc_core is enough to describe and look up scans: it links no LibTorch in any build.
set(DSC_CONSUMER_TARGET dsc::dsc CACHE STRING "dsc::dsc or dsc::dsc_core")
target_link_libraries(dsc_consumer PRIVATE ${DSC_CONSUMER_TARGET})
# The package's variables name the install it was found in (the program itself finds its model
# through dsc::dsc, dsc/resources.hpp).
if(NOT EXISTS "${dsc_MODEL_DIR}/dsc-default.dscm")
  message(FATAL_ERROR "dsc_MODEL_DIR ${dsc_MODEL_DIR} holds no dsc-default.dscm")
endif()
message(STATUS "dsc ${dsc_VERSION}: shipped models in ${dsc_MODEL_DIR}")
