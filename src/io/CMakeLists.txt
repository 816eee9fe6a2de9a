add_library(dsc_io kitti.cpp text.cpp clouds.cpp pcd.cpp ply.cpp descriptor_file.cpp file_buffer.cpp)
target_link_libraries(dsc_io PUBLIC dsc_core)
dsc_warnings(dsc_io)
