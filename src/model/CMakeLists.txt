# dsc_model: the Deep Scan Context network behind dsc::DscMethod and the PointNetVLAD baseline
# (dsc::PointNetVladMethod). Inference always runs on the torch-free fast paths (FastNet, FastPnv:
# OpenBLAS sgemm + plain loops). With DSC_BUILD_TRAINING the LibTorch networks are built in too
# (training, random_init, the reference forward); without them a model file is read straight into
# the fast path, giving the same descriptors bit for bit.
set(DSC_MODEL_INFERENCE_SOURCES graph.cpp fast_netvlad.cpp fast_net.cpp model_file.cpp dsc_method.cpp fast_pnv.cpp
    pointnetvlad_method.cpp locus.cpp locus_method.cpp sgpr.cpp overlapnet.cpp)
if(DSC_BUILD_TRAINING)
  add_library(dsc_model ${DSC_MODEL_INFERENCE_SOURCES} network.cpp pointnetvlad.cpp)
  target_link_libraries(dsc_model PUBLIC ${TORCH_LIBRARIES})
  target_compile_options(dsc_model PRIVATE ${TORCH_CXX_FLAGS})
  target_compile_definitions(dsc_model PRIVATE DSC_HAVE_TORCH=1)
else()
  add_library(dsc_model ${DSC_MODEL_INFERENCE_SOURCES})
endif()
target_include_directories(dsc_model PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_model PUBLIC dsc_features dsc_core
  PRIVATE nlohmann_json::nlohmann_json ${OPENBLAS_LIBRARY})
dsc_warnings(dsc_model)

# The Python module links this torch-free build of the same sources (the fast path gives the same
# descriptors bit for bit), so that `import dsc` does not load LibTorch: a full build's dsc_model
# carries LibTorch for training and its loading would dominate the import time.
if(DSC_BUILD_TRAINING)
  add_library(dsc_model_inference STATIC EXCLUDE_FROM_ALL ${DSC_MODEL_INFERENCE_SOURCES})
  target_include_directories(dsc_model_inference PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    PRIVATE ${NANOFLANN_INCLUDE_DIR})
  target_link_libraries(dsc_model_inference PUBLIC dsc_features dsc_core
    PRIVATE nlohmann_json::nlohmann_json ${OPENBLAS_LIBRARY})
  dsc_warnings(dsc_model_inference)
endif()
