# The CLI end to end: exit codes, outputs and signals on a synthetic sequence.
find_program(DSC_PYTHON3 python3)
if(TARGET dsc AND DSC_PYTHON3 AND DSC_BUILD_TRAINING)  # runs dsc train too
  add_test(NAME hardening_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/hardening_cli.sh)
  set_tests_properties(hardening_cli PROPERTIES TIMEOUT 600
    ENVIRONMENT "DSC=$<TARGET_FILE:dsc>;PYTHON=${DSC_PYTHON3}")
endif()

# The `dsc` command line end to end: the binary is run as a user runs it (DSC=<dsc binary>).
if(TARGET dsc AND TARGET dsc_eval AND TARGET dsc_sim)
  dsc_add_test(test_cli SOURCES test_simulate_cli.cpp test_train_cli.cpp test_loop_cli.cpp test_sgpr_cli.cpp test_locus_cli.cpp test_overlapnet_cli.cpp LIBS dsc_eval dsc_sim dsc_io
    dsc_pose_graph
    nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli PRIVATE DSC_BINARY="$<TARGET_FILE:dsc>")
  add_dependencies(test_cli dsc)
endif()
