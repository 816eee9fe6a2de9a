dsc_add_test(test_index SOURCES test_database.cpp test_loop_closure.cpp LIBS dsc_index Threads::Threads)
if(DSC_HAVE_FAISS)
  target_compile_definitions(test_index PRIVATE DSC_TEST_FAISS=1)  # dsc::ApproximateIndex
endif()
