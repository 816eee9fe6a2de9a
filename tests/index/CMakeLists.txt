dsc_add_test(test_index SOURCES test_database.cpp LIBS dsc_index Threads::Threads)
