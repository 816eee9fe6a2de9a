# dsc_model: the Deep Scan Context network behind dsc::DscMethod. Inference always runs on the
# torch-free fast path (FastNet: OpenBLAS sgemm + gather-max loops). With DSC_BUILD_TRAINING the
# LibTorch network is built in too (training, random_init, the reference forward); without it a
# model file is read straight into the fast path, giving the same descriptors bit for bit.
if(DSC_BUILD_TRAINING)
  add_library(dsc_model graph.cpp network.cpp fast_net.cpp model_file.cpp dsc_method.cpp pointnetvlad.cpp)
  target_link_libraries(dsc_model PUBLIC ${TORCH_LIBRARIES})
  target_compile_options(dsc_model PRIVATE ${TORCH_CXX_FLAGS})
  target_compile_definitions(dsc_model PRIVATE DSC_HAVE_TORCH=1)
else()
  add_library(dsc_model graph.cpp fast_net.cpp model_file.cpp dsc_method.cpp)
endif()
target_include_directories(dsc_model PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_model PUBLIC dsc_features dsc_core
  PRIVATE nlohmann_json::nlohmann_json ${OPENBLAS_LIBRARY})
dsc_warnings(dsc_model)

# The Python module links this torch-free build of the same sources (the fast path gives the same
# descriptors bit for bit), so that `import dsc` does not load LibTorch: a full build's dsc_model
# carries LibTorch for training and its loading would dominate the import time.
if(DSC_BUILD_TRAINING)
  add_library(dsc_model_inference STATIC EXCLUDE_FROM_ALL graph.cpp fast_net.cpp model_file.cpp dsc_method.cpp)
  target_include_directories(dsc_model_inference PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    PRIVATE ${NANOFLANN_INCLUDE_DIR})
  target_link_libraries(dsc_model_inference PUBLIC dsc_features dsc_core
    PRIVATE nlohmann_json::nlohmann_json ${OPENBLAS_LIBRARY})
  dsc_warnings(dsc_model_inference)
endif()
