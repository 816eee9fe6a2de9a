# dsc_registration: geometric verification of loop candidates (Open3D's GICP / point-to-plane ICP).
# Without Open3D (DSC_WITH_OPEN3D=OFF) only yaw_pose is real; registration_available() is false.
add_library(dsc_registration registration.cpp)
target_link_libraries(dsc_registration PUBLIC dsc_core)
if(DSC_WITH_OPEN3D)
  target_link_libraries(dsc_registration PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  target_compile_definitions(dsc_registration PRIVATE DSC_HAVE_OPEN3D=1)
endif()
dsc_warnings(dsc_registration)
