# dsc_index: the place database (exact int8-bounded k-NN, persistence) and the FAISS option.
add_library(dsc_index database.cpp database_io.cpp kernels.cpp loop_closure.cpp loop_pipeline.cpp)
target_link_libraries(dsc_index PUBLIC dsc_core dsc_registration dsc_pose_graph PRIVATE OpenMP::OpenMP_CXX Threads::Threads)
if(DSC_HAVE_FAISS)
  target_sources(dsc_index PRIVATE approximate.cpp)
  target_link_libraries(dsc_index PRIVATE faiss)
else()
  target_sources(dsc_index PRIVATE approximate_none.cpp)  # ApproximateIndex throws: no FAISS
endif()
# No errno from sqrt: lets the bound pass's loop vectorise. Nothing here reads errno.
target_compile_options(dsc_index PRIVATE -fno-math-errno)
dsc_warnings(dsc_index)
