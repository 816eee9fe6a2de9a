# The Python module's tests (python3-pytest): one ctest entry running them all. pytest's exit 5
# (no tests collected) counts as skipped, not failed.
if(TARGET dsc_python AND TARGET dsc AND TARGET dsc_sim)  # its scans are rendered by dsc simulate
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python PROPERTIES SKIP_RETURN_CODE 5 TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;DSC_CLI=$<TARGET_FILE:dsc>;DSC_SHARED_DATA=${DSC_SHARED_DATA}")
endif()
