# One Google Benchmark executable per file: bench/bench_<name>.cpp -> bench_<name>.
# Each links every dsc_* library that exists. Run: build/bench/bench_<name> [--benchmark_filter=...]
file(GLOB DSC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
get_filename_component(DSC_SHARED_DATA_BENCH "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
foreach(src ${DSC_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^bench_" "" component ${name})
  # bench_sim needs the simulator; bench_descriptor times the LibTorch forward beside the fast path,
  # bench_database FAISS beside the exact database.
  if(component IN_LIST DSC_SKIPPED_COMPONENTS OR (name STREQUAL "bench_descriptor" AND NOT DSC_BUILD_TRAINING)
     OR (name STREQUAL "bench_database" AND NOT DSC_HAVE_FAISS))
    continue()
  endif()
  add_executable(${name} ${src})
  target_compile_definitions(${name} PRIVATE DSC_SHARED_DATA="${DSC_SHARED_DATA_BENCH}" DSC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE benchmark::benchmark)
  foreach(c ${DSC_COMPONENTS})
    if(TARGET dsc_${c})
      target_link_libraries(${name} PRIVATE dsc_${c})
    endif()
  endforeach()
  dsc_warnings(${name})
endforeach()

if(TARGET bench_baselines AND TARGET dsc_train)
  target_compile_options(bench_baselines PRIVATE ${TORCH_CXX_FLAGS})
  target_compile_definitions(bench_baselines PRIVATE DSC_BENCH_POINTNETVLAD=1)
  target_include_directories(bench_baselines PRIVATE ${PROJECT_SOURCE_DIR}/src/model)
endif()

# PCL is optional (libpcl-dev, ~1.3 GB, not in scripts/setup.sh): with -DDSC_BENCH_PCL=ON,
# bench_registration also measures PCL's GICP, for the comparison in docs/loop_closure.md. Off by
# default. PCL is found through pkg-config (pcl_registration.pc), not find_package(PCL): Debian
# 12's PCLConfig.cmake pulls in VTK's, whose MPI targets fail CMake's generate step.
option(DSC_BENCH_PCL "bench_registration also measures PCL's GICP (needs libpcl-dev)" OFF)
if(TARGET bench_registration)
  target_link_libraries(bench_registration PRIVATE OpenMP::OpenMP_CXX)
  if(DSC_BENCH_PCL)
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(DSC_PCL REQUIRED IMPORTED_TARGET pcl_registration>=1.12 pcl_common>=1.12)
    target_link_libraries(bench_registration PRIVATE PkgConfig::DSC_PCL)
    target_compile_definitions(bench_registration PRIVATE DSC_HAVE_PCL=1)
  endif()
endif()
