if(TARGET dsc_sim)
  dsc_add_test(test_sim SOURCES test_sim.cpp test_profiles.cpp LIBS dsc_sim dsc_io)
endif()
