# The tool's, not the installed library's: static also under BUILD_SHARED_LIBS.
# dsc_train_data: the torch-free half (feature cache, tuples, augmentation).
add_library(dsc_train_data STATIC feature_cache.cpp tuples.cpp augment.cpp)
target_link_libraries(dsc_train_data PUBLIC dsc_features dsc_core Threads::Threads)
dsc_warnings(dsc_train_data)

# dsc_train: lazy quadruplet loss, validation, curve, trainer (LibTorch inside, torch-free API).
add_library(dsc_train STATIC loss.cpp train_forward.cpp validation.cpp plot.cpp trainer.cpp pnv_trainer.cpp locus_trainer.cpp sgpr_trainer.cpp overlapnet_trainer.cpp)
target_include_directories(dsc_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${PROJECT_SOURCE_DIR}/src/model)
target_link_libraries(dsc_train PUBLIC dsc_train_data dsc_model dsc_eval ${TORCH_LIBRARIES}
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::CAIRO)
target_compile_options(dsc_train PRIVATE ${TORCH_CXX_FLAGS})
dsc_warnings(dsc_train)
