# Two libraries:
#  dsc_eval_core  ground truth, metrics, perturbations, descriptor cache + harness, retrieval,
#                 cairo plots, the pair-evaluation runner and tables (no method, no torch: its
#                 tests start fast)
#  dsc_eval       + the method factory (methods.cpp) and the sources (KITTI folders, simulator),
#                 linking whichever of io/model/baselines/sim exist; what `dsc eval`/`dsc loop` use.
add_library(dsc_eval_core
  ground_truth.cpp
  metrics.cpp
  perturb.cpp
  harness.cpp
  retrieval.cpp
  plot.cpp
  eval.cpp
)
target_include_directories(dsc_eval_core PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_eval_core PUBLIC dsc_core Threads::Threads PRIVATE dsc_index faiss PkgConfig::CAIRO)
dsc_warnings(dsc_eval_core)

add_library(dsc_eval methods.cpp sources.cpp)
target_link_libraries(dsc_eval PUBLIC dsc_eval_core)
# DSC_EVAL_METHODS=OFF builds dsc_eval without model/baselines/sim (only while those are being
# written: the factory then knows no method).
option(DSC_EVAL_METHODS "dsc_eval links dsc_model / dsc_baselines / dsc_sim for the method factory" ON)
set(DSC_EVAL_DEPS io)
if(DSC_EVAL_METHODS)
  list(APPEND DSC_EVAL_DEPS model baselines sim)
endif()
foreach(dep ${DSC_EVAL_DEPS})
  if(TARGET dsc_${dep})
    target_link_libraries(dsc_eval PUBLIC dsc_${dep})
    string(TOUPPER ${dep} DEP)
    target_compile_definitions(dsc_eval PRIVATE DSC_HAVE_${DEP}=1)
  endif()
endforeach()
dsc_warnings(dsc_eval)
target_compile_definitions(dsc_eval PRIVATE DSC_EVAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
