# The thin CLI: one file per sub-command (cmd_<name>.cpp), each registers itself with
# DSC_COMMAND(...). New cmd_*.cpp files are picked up at configure time.
file(GLOB DSC_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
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
