dsc_add_test(test_model SOURCES test_model.cpp test_fast_segmentation.cpp LIBS dsc_model)
target_compile_options(test_model PRIVATE ${TORCH_CXX_FLAGS})
