add_library(dsc_baselines scan_context.cpp)
target_link_libraries(dsc_baselines PUBLIC dsc_core)
target_include_directories(dsc_baselines PRIVATE ${NANOFLANN_INCLUDE_DIR})
# sqrt without errno lets the binning loops vectorise; no other fast-math.
target_compile_options(dsc_baselines PRIVATE -fno-math-errno)
dsc_warnings(dsc_baselines)
