# The Python module's tests (python3-pytest): one ctest entry running them all. pytest's exit 5
# (no tests collected) counts as skipped, not failed.
if(TARGET dsc_python AND TARGET dsc AND TARGET dsc_sim)  # its scans are rendered by dsc simulate
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python PROPERTIES SKIP_RETURN_CODE 5 TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;DSC_CLI=$<TARGET_FILE:dsc>;DSC_SHARED_DATA=${DSC_SHARED_DATA}")
endif()

# `pip wheel --no-build-isolation` of the source tree offline (pyproject.toml, setup.py): the wheel
# installed into a venv imports, finds its shipped model and describes as the build's module does.
if(TARGET dsc_python)
  add_test(NAME python_pip_install COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/pip_install.sh)
  set_tests_properties(python_pip_install PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77 ENVIRONMENT
    "SRC=${PROJECT_SOURCE_DIR};PYTHON=${Python3_EXECUTABLE};BUILD_MODULE=${CMAKE_BINARY_DIR}/python")
endif()
