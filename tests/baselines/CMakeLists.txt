dsc_add_test(test_baselines SOURCES test_scan_context.cpp test_isc.cpp test_m2dp.cpp test_iris.cpp test_ssc.cpp LIBS dsc_baselines dsc_io Threads::Threads)
target_include_directories(test_baselines PRIVATE ${PROJECT_SOURCE_DIR}/src/baselines)
