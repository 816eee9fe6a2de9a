# The thin CLI: one file per sub-command (cmd_<name>.cpp), each registers itself with
# DSC_COMMAND(...). New cmd_*.cpp files are picked up at configure time.
file(GLOB DSC_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# Sub-commands of parts left out of a lighter build (DSC_BUILD_SIMULATOR / DSC_BUILD_TRAINING).
if(NOT TARGET dsc_sim)
  list(FILTER DSC_COMMAND_SOURCES EXCLUDE REGEX "/cmd_(simulate|simcheck)\\.cpp$")
endif()
if(NOT TARGET dsc_train OR NOT TARGET dsc_sim)
  list(FILTER DSC_COMMAND_SOURCES EXCLUDE REGEX "/cmd_train(_locus|_sgpr|_overlapnet)?\\.cpp$")
endif()
if(NOT TARGET dsc_ros2)
  list(FILTER DSC_COMMAND_SOURCES EXCLUDE REGEX "/cmd_ros2\\.cpp$")
endif()
add_executable(dsc main.cpp cli.cpp recipe.cpp ${DSC_COMMAND_SOURCES})
target_include_directories(dsc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CLI11_INCLUDE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(dsc PRIVATE nlohmann_json::nlohmann_json)
# dsc train's defaults are the shipped model's recipe: the file is compiled in, so the two
# cannot differ (reconfigured when it changes).
set(DSC_DEFAULT_RECIPE_FILE ${CMAKE_SOURCE_DIR}/models/dsc-default.recipe.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DSC_DEFAULT_RECIPE_FILE})
file(READ ${DSC_DEFAULT_RECIPE_FILE} DSC_DEFAULT_RECIPE)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/default_recipe.hpp CONTENT
  "#pragma once\n// Generated from models/dsc-default.recipe.json by apps/dsc/CMakeLists.txt.\nconstexpr const char* kDefaultRecipe = R\"dscrecipe(@DSC_DEFAULT_RECIPE@)dscrecipe\";\n"
  @ONLY)
foreach(c ${DSC_COMPONENTS})
  if(TARGET dsc_${c})
    target_link_libraries(dsc PRIVATE dsc_${c})
  endif()
endforeach()
dsc_warnings(dsc)
# bin/dsc beside share/dsc (see the top-level CMakeLists.txt); apps/dsc/dsc stays as a link.
set_target_properties(dsc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(EXISTS ${CMAKE_CURRENT_BINARY_DIR}/dsc AND NOT IS_SYMLINK ${CMAKE_CURRENT_BINARY_DIR}/dsc)
  file(REMOVE ${CMAKE_CURRENT_BINARY_DIR}/dsc)  # a binary of an older layout
endif()
file(CREATE_LINK ../../bin/dsc ${CMAKE_CURRENT_BINARY_DIR}/dsc SYMBOLIC)
