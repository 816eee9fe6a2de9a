cmake_minimum_required(VERSION 3.18)
project(dsc VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(DSC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DSC_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(DSC_NATIVE "Compile with -march=native" OFF)
# `make fuzz`: libFuzzer harnesses (fuzz/), every target built with ASan + UBSan. Needs clang.
option(DSC_FUZZ "Build the libFuzzer harnesses with ASan + UBSan (clang)" OFF)
if(DSC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DSC_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
  endif()
  add_compile_options(-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# System packages first (Debian 12); scripts/setup.sh installs them.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)          # must precede faiss
find_package(faiss REQUIRED)
find_package(Torch REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Open3D REQUIRED)         # registration (libopen3d-dev)
find_package(Ceres REQUIRED)          # pose graph (libceres-dev)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_library(OPENBLAS_LIBRARY openblas)

# Strict warnings for our own targets only.
function(dsc_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Werror=return-type -Wnon-virtual-dtor)
  if(DSC_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()

# Libraries are one folder per concept under src/; each folder defines dsc_<concept>.
set(DSC_COMPONENTS core io features model baselines methods registration pose_graph index sim sources eval train)
foreach(c ${DSC_COMPONENTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${c}/CMakeLists.txt)
    add_subdirectory(src/${c})
  endif()
endforeach()

add_subdirectory(apps/dsc)

if(DSC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
if(DSC_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
