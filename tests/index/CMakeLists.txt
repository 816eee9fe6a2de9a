dsc_add_test(test_index SOURCES test_database.cpp test_loop_closure.cpp LIBS dsc_index Threads::Threads)
