# Registration itself (Open3D: DSC_WITH_OPEN3D); without it only yaw_pose is real.
if(DSC_WITH_OPEN3D)
  dsc_add_test(test_registration SOURCES test_registration.cpp LIBS dsc_registration OpenMP::OpenMP_CXX)
  dsc_add_test(test_open3d_parity SOURCES test_open3d_parity.cpp LIBS dsc_registration dsc_io Open3D::Open3D OpenMP::OpenMP_CXX)
  dsc_add_test(test_real_revisits SOURCES test_real_revisits.cpp LIBS dsc_registration dsc_index dsc_io)
endif()
