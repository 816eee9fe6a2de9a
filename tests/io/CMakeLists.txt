dsc_add_test(test_io SOURCES test_kitti.cpp test_clouds.cpp test_descriptor_file.cpp LIBS dsc_io)
