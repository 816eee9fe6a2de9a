# The thin CLI: one file per sub-command (cmd_<name>.cpp), each registers itself with
# DSC_COMMAND(...). New cmd_*.cpp files are picked up at configure time.
file(GLOB DSC_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(dsc main.cpp cli.cpp ${DSC_COMMAND_SOURCES})
target_include_directories(dsc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CLI11_INCLUDE_DIR})
foreach(c ${DSC_COMPONENTS})
  if(TARGET dsc_${c})
    target_link_libraries(dsc PRIVATE dsc_${c})
  endif()
endforeach()
dsc_warnings(dsc)
