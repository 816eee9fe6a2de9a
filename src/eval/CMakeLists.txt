# dsc_eval: ground truth, metrics, perturbations, descriptor cache + harness, retrieval timing,
# cairo plots, tables and the method factory used by `dsc eval` and `dsc loop`.
add_library(dsc_eval
  ground_truth.cpp
  metrics.cpp
  perturb.cpp
  harness.cpp
  retrieval.cpp
  plot.cpp
  methods.cpp
  eval.cpp
  sources.cpp
)
target_include_directories(dsc_eval PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_eval PUBLIC dsc_core Threads::Threads PRIVATE faiss PkgConfig::CAIRO nlohmann_json::nlohmann_json)
# The method factory (methods.cpp) uses whichever of model/baselines exist. DSC_EVAL_METHODS=OFF
# builds the evaluation core alone (tests with fake methods) while those are being written.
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
