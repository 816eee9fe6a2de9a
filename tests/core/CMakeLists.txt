dsc_add_test(test_core SOURCES test_atomic_file.cpp test_distance.cpp test_fnv1a.cpp test_resources.cpp LIBS dsc_core)
