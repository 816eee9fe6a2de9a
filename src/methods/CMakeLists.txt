# dsc_methods: the method registry (make_method by name, fingerprints) beside the Method
# interface; links whichever of dsc_model / dsc_baselines this build has.
add_library(dsc_methods registry.cpp)
target_link_libraries(dsc_methods PUBLIC dsc_core)
foreach(dep model baselines)
  if(TARGET dsc_${dep})
    target_link_libraries(dsc_methods PUBLIC dsc_${dep})
    string(TOUPPER ${dep} DEP)
    target_compile_definitions(dsc_methods PRIVATE DSC_HAVE_${DEP}=1)
  endif()
endforeach()
dsc_warnings(dsc_methods)
