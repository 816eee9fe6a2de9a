set(DSC_EVAL_TEST_LIBS dsc_eval_core)
if(DSC_BUILD_PLOTS)
  list(APPEND DSC_EVAL_TEST_LIBS PkgConfig::CAIRO)  # reads the written PNGs back
endif()
if(TARGET dsc_io)
  list(APPEND DSC_EVAL_TEST_LIBS dsc_io)
endif()
dsc_add_test(test_eval SOURCES
  test_metrics.cpp
  test_ground_truth.cpp
  test_perturb.cpp
  test_harness.cpp
  test_harness_past.cpp
  test_eval_run.cpp
  LIBS ${DSC_EVAL_TEST_LIBS})
if(TARGET dsc_io)
  target_compile_definitions(test_eval PRIVATE DSC_HAVE_IO=1)
endif()
if(DSC_BUILD_PLOTS)
  target_compile_definitions(test_eval PRIVATE DSC_TEST_PLOTS=1)
endif()

# The evaluation with the real methods (needs the baselines; the DSC model where built).
if(TARGET dsc_baselines AND TARGET dsc_io)
  dsc_add_test(test_eval_methods SOURCES test_eval_methods.cpp test_method_inputs.cpp test_pair_choice.cpp LIBS dsc_eval)
  if(TARGET dsc_model AND DSC_BUILD_TRAINING)  # random weights are the LibTorch network's
    target_compile_definitions(test_eval_methods PRIVATE DSC_EVAL_HAVE_MODEL=1 DSC_EVAL_HAVE_TORCH=1)
  endif()
  if(TARGET dsc_sim)
    # open_simulated and the per-sequence world profiles.
    target_sources(test_eval_methods PRIVATE test_sim_source.cpp)
    target_link_libraries(test_eval_methods PRIVATE dsc_sim)
  endif()
endif()
