# The Python module `dsc` (pybind11): built as <build>/python/dsc*.so (PYTHONPATH=<build>/python),
# installed to P/lib/pythonX.Y/site-packages, where the interpreter of prefix P looks (a Python
# installed there or a venv made there; with another interpreter PYTHONPATH names the folder). It
# finds the shipped model and data from its own location like the CLI (<build>/share/dsc,
# P/share/dsc: four levels up). `pip install .` builds it too (setup.py).
pybind11_add_module(dsc_python dsc_python.cpp)
set_target_properties(dsc_python PROPERTIES OUTPUT_NAME dsc LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
# The torch-free model library: `import dsc` does not load LibTorch (src/model/CMakeLists.txt).
if(TARGET dsc_model_inference)
  set(DSC_PYTHON_MODEL dsc_model_inference)
else()
  set(DSC_PYTHON_MODEL dsc_model)
endif()
target_link_libraries(dsc_python PRIVATE ${DSC_PYTHON_MODEL} dsc_baselines dsc_index dsc_sources dsc_io dsc_eval_core)
dsc_warnings(dsc_python)
target_compile_options(dsc_python PRIVATE -Wno-shadow)  # pybind11's own headers
# lib, not CMAKE_INSTALL_LIBDIR: Python's own layout (lib/x86_64-linux-gnu under /usr is not it).
set(DSC_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
  CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS dsc_python LIBRARY DESTINATION ${DSC_PYTHON_INSTALL_DIR})
install(CODE "message(STATUS \"dsc: the Python module is in \${CMAKE_INSTALL_PREFIX}/${DSC_PYTHON_INSTALL_DIR} (PYTHONPATH for an interpreter of another prefix)\")")
