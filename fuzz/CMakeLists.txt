# Fuzz harnesses of every parser and loader (docs/io.md, fuzzing).
#  - With -DDSC_FUZZ=ON (clang; `make fuzz`): fuzz_<name> libFuzzer executables, ASan + UBSan on
#    them and on every library they link; target fuzz_all.
#  - Otherwise (the normal build): replay_<name>, the same harness with a plain main(), and the
#    tests fuzz_replay_<name>, which run the generated seed corpus and every input a fuzzer ever
#    found (fuzz/regressions/<name>/) through it.
# Seeds: make_seeds (the product's own writers) and make_source_seeds.py (recordings and pose
# files by the independent writers of the dsc_sources fixtures). Each harness links only the
# libraries it reads with; the fuzz build builds nothing else (dsc_sources without the simulator).
set(DSC_FUZZ_HARNESSES scan_bin pcd ply ground_truth stamped_poses eval_text descriptor_file model_file database
  cache_entry method_points pointcloud2 rosbag ros2_db3 mcap pnv_model_file mcap_large rosbag_large ros2_db3_large)
set(DSC_FUZZ_LIBS_scan_bin dsc_io)
set(DSC_FUZZ_LIBS_pcd dsc_io)
set(DSC_FUZZ_LIBS_ply dsc_io)
set(DSC_FUZZ_LIBS_stamped_poses dsc_sources)
set(DSC_FUZZ_LIBS_pointcloud2 dsc_sources)
set(DSC_FUZZ_LIBS_rosbag dsc_sources)
set(DSC_FUZZ_LIBS_ros2_db3 dsc_sources)
set(DSC_FUZZ_LIBS_mcap dsc_sources)
# The large-declared-size variants (fuzz_large.hpp) write their bombs with the codecs themselves.
find_package(BZip2 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
set(DSC_FUZZ_LIBS_mcap_large dsc_sources PkgConfig::ZSTD PkgConfig::LZ4 BZip2::BZip2)
set(DSC_FUZZ_LIBS_rosbag_large dsc_sources PkgConfig::ZSTD PkgConfig::LZ4 BZip2::BZip2)
set(DSC_FUZZ_LIBS_ros2_db3_large dsc_sources PkgConfig::ZSTD PkgConfig::LZ4 BZip2::BZip2 SQLite::SQLite3)
set(DSC_FUZZ_LIBS_ground_truth dsc_io)
set(DSC_FUZZ_LIBS_eval_text dsc_eval_core)
set(DSC_FUZZ_LIBS_descriptor_file dsc_io)
set(DSC_FUZZ_LIBS_model_file dsc_model)
set(DSC_FUZZ_LIBS_pnv_model_file dsc_model)
set(DSC_FUZZ_LIBS_database dsc_index)
set(DSC_FUZZ_LIBS_cache_entry dsc_eval_core)
set(DSC_FUZZ_LIBS_method_points dsc_baselines)

foreach(lib dsc_io dsc_index dsc_eval_core dsc_model dsc_baselines dsc_sources)
  if(NOT TARGET ${lib})
    message(STATUS "fuzz: ${lib} is not built; no fuzz harnesses")
    return()
  endif()
endforeach()

add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE dsc_io dsc_index dsc_eval_core dsc_model)
dsc_warnings(make_seeds)

if(DSC_FUZZ)
  add_custom_target(fuzz_all)
  add_dependencies(fuzz_all make_seeds)
endif()
foreach(name ${DSC_FUZZ_HARNESSES})
  if(DSC_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} fuzz_${name}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all ${exe})
  else()
    set(exe replay_${name})
    add_executable(${exe} fuzz_${name}.cpp replay_main.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE ${DSC_FUZZ_LIBS_${name}})
  dsc_warnings(${exe})
  if(NOT DSC_FUZZ AND DSC_BUILD_TESTS)
    set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set(extra)
    if(EXISTS ${regressions})
      set(extra ${regressions})
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND ${exe} ${CMAKE_CURRENT_BINARY_DIR}/seeds/${name} ${extra})
    set_tests_properties(fuzz_replay_${name} PROPERTIES FIXTURES_REQUIRED fuzz_seeds TIMEOUT 300)
  endif()
endforeach()

if(NOT DSC_FUZZ AND DSC_BUILD_TESTS)
  get_filename_component(DSC_FUZZ_SHARED "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
  add_test(NAME fuzz_seeds COMMAND make_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds ${DSC_FUZZ_SHARED})
  add_test(NAME fuzz_source_seeds COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_source_seeds.py
    ${CMAKE_CURRENT_BINARY_DIR}/seeds)
  set_tests_properties(fuzz_seeds fuzz_source_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
endif()
