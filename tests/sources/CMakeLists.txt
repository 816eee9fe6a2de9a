# The recordings are written once per test run by make_fixtures.sh (python3-rosbag, sqlite3,
# python3-lz4 / python3-zstandard; scripts/setup.sh installs them) into the build tree.
set(DSC_SOURCES_FIXTURES ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
# Like dsc_add_test, with the fixture dependency (tests that need the recordings skip without them).
find_package(SQLite3 REQUIRED)  # test_bounds writes .db3 files with views
add_executable(test_sources test_sources.cpp test_parsers.cpp test_bounds.cpp)
target_link_libraries(test_sources PRIVATE dsc_test_common dsc_sources dsc_methods SQLite::SQLite3)
target_compile_definitions(test_sources PRIVATE DSC_SOURCES_FIXTURES="${DSC_SOURCES_FIXTURES}")
dsc_warnings(test_sources)
gtest_discover_tests(test_sources DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED sources_data)
if(TARGET dsc)
  add_test(NAME sources_fixtures COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_fixtures.sh ${DSC_SOURCES_FIXTURES})
  set_tests_properties(sources_fixtures PROPERTIES FIXTURES_SETUP sources_data TIMEOUT 600
    ENVIRONMENT "DSC=$<TARGET_FILE:dsc>;SHARED=${DSC_SHARED_DATA}")
endif()
if(TARGET dsc AND DSC_BUILD_TRAINING)  # describes with random weights (dsc describe --random-init)
  add_test(NAME sources_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sources_cli.sh)
  set_tests_properties(sources_cli PROPERTIES FIXTURES_REQUIRED sources_data TIMEOUT 300
    ENVIRONMENT "DSC=$<TARGET_FILE:dsc>;FX=${DSC_SOURCES_FIXTURES}")
endif()
