add_library(dsc_baselines polar.cpp scan_context.cpp intensity_scan_context.cpp m2dp.cpp lidar_iris.cpp
  semantic_scan_context.cpp factory.cpp)
target_link_libraries(dsc_baselines PUBLIC dsc_core)
target_include_directories(dsc_baselines PRIVATE ${NANOFLANN_INCLUDE_DIR})
# sqrt without errno and selects without FP-trap worries let the binning loops vectorise
# (results unchanged: IEEE arithmetic, no reassociation, no fast-math). No FMA contraction, so
# the AVX2 / AVX-512 clones of the vector loops (polar.hpp) give bit-identical descriptors.
target_compile_options(dsc_baselines PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)
dsc_warnings(dsc_baselines)
