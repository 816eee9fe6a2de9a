# dsc_sources: every sequence source (KITTI folders, folders of scans, ROS 1 / ROS 2 / MCAP bags,
# MulRan, NCLT, the simulator adapter, concatenation) behind dsc/sources.hpp. Bag chunks are
# decompressed with libbz2, liblz4 and libzstd; .db3 bags are read with libsqlite3.
find_package(BZip2 REQUIRED)
find_package(SQLite3 REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(dsc_sources sources.cpp input.cpp folders.cpp ground_truth.cpp pointcloud2.cpp livox.cpp bag_file.cpp
  rosbag.cpp ros2.cpp mcap.cpp)
target_link_libraries(dsc_sources PUBLIC dsc_core dsc_io PRIVATE BZip2::BZip2 SQLite::SQLite3 PkgConfig::LZ4 PkgConfig::ZSTD)
# The fuzz build (DSC_FUZZ) reads recordings only: no simulator adapter, so no Embree under ASan.
if(TARGET dsc_sim AND NOT DSC_FUZZ)
  target_link_libraries(dsc_sources PUBLIC dsc_sim)
  target_compile_definitions(dsc_sources PRIVATE DSC_HAVE_SIM=1)
endif()
dsc_warnings(dsc_sources)
