dsc_add_test(test_baselines SOURCES test_scan_context.cpp LIBS dsc_baselines dsc_io)
target_include_directories(test_baselines PRIVATE ${PROJECT_SOURCE_DIR}/src/baselines)
