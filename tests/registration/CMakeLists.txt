dsc_add_test(test_registration SOURCES test_registration.cpp LIBS dsc_registration OpenMP::OpenMP_CXX)
