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
# What the full tool holds beyond inference. All OFF: the descriptor (DSC's torch-free fast
# path), the baselines, the database, loop closure and `dsc describe / loop / eval --sequence`
# with Eigen, nanoflann, OpenBLAS and nlohmann-json only (docs/install.md).
option(DSC_BUILD_TRAINING "LibTorch network and training (dsc train, DscMethod::random_init)" ON)
option(DSC_BUILD_SIMULATOR "LiDAR simulator, Embree (dsc simulate, dsc eval --sim)" ON)
option(DSC_BUILD_PLOTS "PNG plots of evaluations and training curves, cairo" ON)
set(DSC_WITH_FAISS AUTO CACHE STRING "FAISS approximate index (dsc::ApproximateIndex): ON, OFF or AUTO (when found)")
set_property(CACHE DSC_WITH_FAISS PROPERTY STRINGS ON OFF AUTO)
# Geometric verification of loops (Open3D) and pose-graph optimisation (Ceres). Without them the
# library keeps the unverified loop closure and the pose-graph files, drift and ATE; `dsc loop`
# then needs --no-verify and refuses --optimize.
option(DSC_WITH_OPEN3D "Loop verification by registration, Open3D (dsc_registration)" ON)
option(DSC_WITH_CERES "Pose-graph optimisation, Ceres (dsc_pose_graph)" ON)

# System packages first (Debian 12); scripts/setup.sh installs them.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)          # must precede faiss
if(DSC_WITH_FAISS STREQUAL "AUTO")
  find_package(faiss QUIET)
elseif(DSC_WITH_FAISS)
  find_package(faiss REQUIRED)
endif()
if(faiss_FOUND)
  set(DSC_HAVE_FAISS ON)
else()
  set(DSC_HAVE_FAISS OFF)
endif()
if(DSC_BUILD_TRAINING)
  find_package(Torch REQUIRED)
endif()
if(DSC_BUILD_SIMULATOR)
  find_package(embree 3.13 REQUIRED)
endif()
find_package(nlohmann_json REQUIRED)
if(DSC_WITH_OPEN3D)
  find_package(Open3D REQUIRED)       # registration (libopen3d-dev)
endif()
if(DSC_WITH_CERES)
  find_package(Ceres REQUIRED)        # pose graph (libceres-dev)
endif()
find_package(PkgConfig REQUIRED)
if(DSC_BUILD_PLOTS OR DSC_BUILD_SIMULATOR OR DSC_BUILD_TRAINING)
  # the simulator's bird's-eye views and the training curve are PNGs too
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
endif()
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_library(OPENBLAS_LIBRARY openblas REQUIRED)
message(STATUS "dsc: training ${DSC_BUILD_TRAINING}, simulator ${DSC_BUILD_SIMULATOR}, plots ${DSC_BUILD_PLOTS}, "
               "FAISS ${DSC_HAVE_FAISS}, Open3D ${DSC_WITH_OPEN3D}, Ceres ${DSC_WITH_CERES}")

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
set(DSC_SKIPPED_COMPONENTS)
if(NOT DSC_BUILD_SIMULATOR)
  list(APPEND DSC_SKIPPED_COMPONENTS sim)
endif()
if(NOT DSC_BUILD_TRAINING)
  list(APPEND DSC_SKIPPED_COMPONENTS train)
endif()
foreach(c ${DSC_COMPONENTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${c}/CMakeLists.txt AND NOT c IN_LIST DSC_SKIPPED_COMPONENTS)
    add_subdirectory(src/${c})
  endif()
endforeach()

add_subdirectory(apps/dsc)

# The build tree is laid out like an install: build/bin/dsc finds build/share/dsc/{models,data}
# (links to the source tree's models/ and data/) exactly as P/bin/dsc finds P/share/dsc
# (include/dsc/resources.hpp); nothing of this machine's paths is compiled in.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/dsc)
foreach(d models data)
  if(NOT EXISTS ${CMAKE_BINARY_DIR}/share/dsc/${d})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${d} ${CMAKE_BINARY_DIR}/share/dsc/${d} SYMBOLIC)
  endif()
endforeach()

include(cmake/install.cmake)

# Python bindings (`import dsc`): AUTO builds them where pybind11 and the Python headers are found.
set(DSC_BUILD_PYTHON AUTO CACHE STRING "Python module dsc (pybind11): ON, OFF or AUTO")
set_property(CACHE DSC_BUILD_PYTHON PROPERTY STRINGS ON OFF AUTO)
if(DSC_BUILD_PYTHON STREQUAL "ON" OR DSC_BUILD_PYTHON STREQUAL "AUTO")
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's: python3-numpy and python3-pytest are for it
  endif()
  if(DSC_BUILD_PYTHON STREQUAL "ON")
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
    find_package(pybind11 CONFIG REQUIRED)
  else()
    find_package(Python3 QUIET COMPONENTS Interpreter Development.Module)
    if(Python3_FOUND)
      find_package(pybind11 CONFIG QUIET)
    endif()
  endif()
  if(Python3_FOUND AND pybind11_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
    add_subdirectory(python)
    message(STATUS "dsc: Python module for ${Python3_EXECUTABLE}")
  else()
    message(STATUS "dsc: no Python module (pybind11-dev / python3-dev not found)")
  endif()
endif()

if(DSC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(DSC_FUZZ OR DSC_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()
if(DSC_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
