# dsc as others get it:
#  install_consumer       `cmake --install` into a prefix that is then moved; its dsc finds the
#                         shipped model and data by itself; examples/consumer is built against it
#                         with find_package(dsc) and with pkg-config, and gives the CLI's bytes.
#  light_build_identical  the torch-free configuration (`make light`: no LibTorch, Embree, cairo,
#                         FAISS) gives the same descriptors (DSC, PointNetVLAD) and loop closures
#                         bit for bit and, installed, as a library without LibTorch (skipped
#                         when that build is absent).
if(TARGET dsc AND TARGET dsc_sim)  # install_consumer renders its scan with dsc simulate
  add_test(NAME install_consumer COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE ENVIRONMENT
    "BUILD=${CMAKE_BINARY_DIR};SRC=${PROJECT_SOURCE_DIR};CONFIG=$<CONFIG>;PREFIX_PATH=${CMAKE_PREFIX_PATH}")
  add_test(NAME light_build_identical COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/light_build.sh)
  set_tests_properties(light_build_identical PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT
    "FULL=$<TARGET_FILE:dsc>;LIGHT=${DSC_LIGHT_BUILD_DIR}/bin/dsc;SRC=${PROJECT_SOURCE_DIR};SHARED=${DSC_SHARED_DATA}")
endif()
