# test_model.cpp compares the fast path with the LibTorch network (training builds only).
set(DSC_MODEL_TEST_SOURCES test_fast_segmentation.cpp test_shipped_model.cpp test_locus.cpp test_locus_temporal.cpp test_sgpr.cpp test_overlapnet.cpp)
if(DSC_BUILD_TRAINING)
  list(PREPEND DSC_MODEL_TEST_SOURCES test_model.cpp)
endif()
dsc_add_test(test_model SOURCES ${DSC_MODEL_TEST_SOURCES} LIBS dsc_model dsc_io)
target_compile_options(test_model PRIVATE ${TORCH_CXX_FLAGS})

# `dsc describe` end to end (skipped without ../shared/data; random weights: LibTorch builds).
if(TARGET dsc AND DSC_BUILD_TRAINING)
  add_test(NAME describe_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/describe_cli.sh)
  set_tests_properties(describe_cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
    ENVIRONMENT "DSC=$<TARGET_FILE:dsc>;SHARED=${DSC_SHARED_DATA}")
endif()

# PointNetVLAD: its fast path against the LibTorch network, and its training (full builds only).
if(TARGET dsc_train)
  dsc_add_test(test_pointnetvlad SOURCES test_pointnetvlad.cpp LIBS dsc_model dsc_methods dsc_train dsc_io)
  target_compile_options(test_pointnetvlad PRIVATE ${TORCH_CXX_FLAGS})
  target_include_directories(test_pointnetvlad PRIVATE ${PROJECT_SOURCE_DIR}/src/model)
endif()
