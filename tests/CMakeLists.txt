# One test executable per concept, tests/<concept>/ mirrors src/<concept>/.
# Tests that read ../shared/data skip themselves (GTEST_SKIP) where it is absent.
get_filename_component(DSC_SHARED_DATA_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(DSC_SHARED_DATA "${DSC_SHARED_DATA_DEFAULT}" CACHE PATH "Real data folder used by tests when present")

add_library(dsc_test_common INTERFACE)
target_include_directories(dsc_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_definitions(dsc_test_common INTERFACE
  DSC_SHARED_DATA="${DSC_SHARED_DATA}" DSC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(dsc_test_common INTERFACE GTest::gtest GTest::gtest_main)

# dsc_add_test(name SOURCES ... LIBS ...)
function(dsc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE dsc_test_common ${T_LIBS})
  dsc_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# The light (torch-free) build compared with this one by tests/install (`make light` puts it here).
set(DSC_LIGHT_BUILD_DIR "${CMAKE_BINARY_DIR}/light" CACHE PATH "Build folder of the torch-free configuration")

foreach(c ${DSC_COMPONENTS} apps install python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${c}/CMakeLists.txt)
    add_subdirectory(${c})
  endif()
endforeach()
