# `cmake --install build --prefix P`: the dsc CLI (P/bin), the library a SLAM system links
# (descriptor, baselines, database, loop closure, readers: P/lib, P/include/dsc), the shipped
# models and data (P/share/dsc), a CMake package (find_package(dsc) -> dsc::dsc) and a
# pkg-config file (P/lib/pkgconfig/dsc.pc). The CLI finds P/share/dsc from its own location, so
# the tree may be moved anywhere (include/dsc/resources.hpp).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The library: every part a SLAM system or a tool may link, in link order. The simulator goes in
# where it is built because the sequence sources include its adapter (sources::open_simulated);
# its headers stay with the tool.
set(DSC_LIBRARY_PARTS)
foreach(t dsc_methods dsc_model dsc_baselines dsc_sources dsc_sim dsc_index dsc_registration dsc_pose_graph
          dsc_io dsc_features dsc_core)
  if(TARGET ${t})
    list(APPEND DSC_LIBRARY_PARTS ${t})
  endif()
endforeach()
add_library(dsc_library INTERFACE)
target_link_libraries(dsc_library INTERFACE ${DSC_LIBRARY_PARTS})
set_target_properties(dsc_library PROPERTIES EXPORT_NAME dsc)
add_library(dsc::dsc ALIAS dsc_library)

# dsc::dsc_core: what a program that describes scans and keeps a place database needs (DSC on
# the fast path, the baselines, the database and loop closure, the readers), without LibTorch
# and without the simulator's Embree in every build: a full build's dsc_model carries the
# LibTorch network for training, so this target takes the torch-free build of the same sources
# (dsc_model_inference, what the Python module links; the descriptors are the same bit for bit).
# Link dsc::dsc or dsc::dsc_core, not both (the two model libraries define the same symbols).
if(TARGET dsc_model_inference)
  set_target_properties(dsc_model_inference PROPERTIES EXCLUDE_FROM_ALL FALSE)  # installed
  set(DSC_CORE_LIBRARY_PARTS dsc_model_inference)
else()
  set(DSC_CORE_LIBRARY_PARTS dsc_model)
endif()
list(APPEND DSC_CORE_LIBRARY_PARTS dsc_baselines dsc_index dsc_io dsc_features dsc_core)
add_library(dsc_core_library INTERFACE)
target_link_libraries(dsc_core_library INTERFACE ${DSC_CORE_LIBRARY_PARTS})
set_target_properties(dsc_core_library PROPERTIES EXPORT_NAME dsc_core)
add_library(dsc::dsc_core ALIAS dsc_core_library)
set(DSC_INSTALLED_PARTS ${DSC_LIBRARY_PARTS} ${DSC_CORE_LIBRARY_PARTS})
list(REMOVE_DUPLICATES DSC_INSTALLED_PARTS)

foreach(t ${DSC_INSTALLED_PARTS})
  string(REGEX REPLACE "^dsc_" "" short ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${short})
endforeach()

# -DBUILD_SHARED_LIBS=ON: versioned shared libraries (libdsc_core.so.0.1.0, SONAME
# libdsc_core.so.0.1: the package's compatibility is SameMinorVersion) that find each other in
# their folder; the CLI finds them in ../lib.
foreach(t ${DSC_INSTALLED_PARTS})
  get_target_property(type ${t} TYPE)
  if(type STREQUAL "SHARED_LIBRARY")
    set_target_properties(${t} PROPERTIES VERSION ${PROJECT_VERSION}
      SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} INSTALL_RPATH "$ORIGIN")
  endif()
endforeach()

set(DSC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dsc)
install(TARGETS ${DSC_INSTALLED_PARTS} dsc_library dsc_core_library EXPORT dscTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT dscTargets NAMESPACE dsc:: DESTINATION ${DSC_CMAKE_DIR})

# Public headers of the installed parts (the simulator, training and evaluation headers belong
# to the tool, not to the library).
file(GLOB DSC_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/dsc/*.hpp)
list(FILTER DSC_PUBLIC_HEADERS EXCLUDE REGEX "/(simulator|train|ros2)\\.hpp$")
install(FILES ${DSC_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dsc)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/dsc/sources DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dsc)

if(TARGET dsc)
  # Keep the paths of external shared libraries (LibTorch lives outside the system folders).
  set_target_properties(dsc PROPERTIES INSTALL_RPATH_USE_LINK_PATH TRUE INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS dsc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dsc/models
  FILES_MATCHING PATTERN "*.dscm" PATTERN "*.pt" PATTERN "*.md" PATTERN "*.json")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dsc/data)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/dsc OPTIONAL)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/dscConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/dscConfig.cmake INSTALL_DESTINATION ${DSC_CMAKE_DIR}
  PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dscConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dscConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/dscConfigVersion.cmake
  DESTINATION ${DSC_CMAKE_DIR})

# pkg-config: the same libraries in link order, with what they need after them (they are static
# archives). The prefix is the .pc file's own location, so a moved tree still works.
set(DSC_PC_LIBS)
foreach(t ${DSC_LIBRARY_PARTS})
  string(APPEND DSC_PC_LIBS " -l${t}")
endforeach()
set(DSC_PC_PRIVATE "-lbz2 -lsqlite3 -llz4 -lzstd")
if(DSC_HAVE_FAISS)
  string(APPEND DSC_PC_PRIVATE " -lfaiss")
endif()
if(DSC_WITH_OPEN3D)
  string(APPEND DSC_PC_PRIVATE " -lOpen3D")
endif()
if(DSC_WITH_CERES)
  string(APPEND DSC_PC_PRIVATE " -lceres -lglog")
endif()
if(TARGET dsc_sim)
  string(APPEND DSC_PC_PRIVATE " -lembree3 -lcairo")
endif()
string(APPEND DSC_PC_PRIVATE " -lopenblas ${OpenMP_CXX_FLAGS} -lpthread -ldl")
if(DSC_BUILD_TRAINING)
  get_filename_component(DSC_TORCH_LIBDIR "${c10_LIBRARY}" DIRECTORY)
  string(APPEND DSC_PC_PRIVATE " -L${DSC_TORCH_LIBDIR} -Wl,-rpath,${DSC_TORCH_LIBDIR} -ltorch -ltorch_cpu -lc10")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/dsc.pc.in ${CMAKE_CURRENT_BINARY_DIR}/dsc.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dsc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
