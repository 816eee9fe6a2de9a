# The Python module `dsc` (pybind11): built as <build>/python/dsc*.so (PYTHONPATH=<build>/python),
# installed to P/lib/python3/dist-packages. It finds the shipped model and data from its own
# location like the CLI (<build>/share/dsc, P/share/dsc).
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
install(TARGETS dsc_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
