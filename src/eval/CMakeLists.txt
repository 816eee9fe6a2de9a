# Two libraries:
#  dsc_eval_core  ground truth, metrics, perturbations, descriptor cache + harness, retrieval,
#                 cairo plots, the pair-evaluation runner and tables (no method, no torch: its
#                 tests start fast)
#  dsc_eval       + the pair lists of sources (dsc_sources) and the cache fingerprints of methods
#                 (dsc_methods): what `dsc eval` uses. Nothing online links it.
# Both are the tool's, not the installed library's: static also under BUILD_SHARED_LIBS.
add_library(dsc_eval_core STATIC
  ground_truth.cpp
  metrics.cpp
  perturb.cpp
  harness.cpp
  retrieval.cpp
  eval.cpp
)
if(DSC_BUILD_PLOTS)
  target_sources(dsc_eval_core PRIVATE plot.cpp)
  target_link_libraries(dsc_eval_core PRIVATE PkgConfig::CAIRO)
else()
  target_sources(dsc_eval_core PRIVATE plot_none.cpp)
endif()
target_include_directories(dsc_eval_core PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_eval_core PUBLIC dsc_core Threads::Threads PRIVATE dsc_index)
dsc_warnings(dsc_eval_core)

add_library(dsc_eval STATIC methods.cpp pair_sets.cpp)
target_link_libraries(dsc_eval PUBLIC dsc_eval_core dsc_sources dsc_methods)
dsc_warnings(dsc_eval)
