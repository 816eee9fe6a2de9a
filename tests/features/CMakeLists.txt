dsc_add_test(test_features SOURCES test_segmentation.cpp test_features.cpp LIBS dsc_features)
