# dsc_model: the Deep Scan Context network (LibTorch for training, a torch-free fast path for
# inference) behind dsc::DscMethod.
add_library(dsc_model graph.cpp network.cpp fast_net.cpp model_file.cpp dsc_method.cpp)
target_include_directories(dsc_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(dsc_model PUBLIC dsc_features dsc_core ${TORCH_LIBRARIES}
  PRIVATE nlohmann_json::nlohmann_json ${OPENBLAS_LIBRARY})
target_compile_options(dsc_model PRIVATE ${TORCH_CXX_FLAGS})
target_compile_definitions(dsc_model PRIVATE DSC_MODEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dsc_warnings(dsc_model)
