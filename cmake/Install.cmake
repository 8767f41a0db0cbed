# `cmake --install build --prefix P` (docs/embedding.md): the tools, the
# runtime and toolchain as shared libraries with their headers, the shipped
# data under share/handtrack/, and the CMake package handtrackConfig.cmake
# with the namespaced targets handtrack::runtime and handtrack::toolchain.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The runtime (tracking: RoI, reinitializer inference, fitter, renderers,
# IO) and the toolchain (generation, training, evaluation), each one shared
# library built from the modules' static libraries. Their dependencies stay
# inside; consumers see only Eigen and nlohmann-json (in public headers).
set(HANDTRACK_RUNTIME_MODULES
  handtrack_util handtrack_geometry handtrack_image handtrack_hand
  handtrack_render handtrack_io handtrack_public_datasets handtrack_learn
  handtrack_optim handtrack_reinit handtrack_track)
set(HANDTRACK_TOOLCHAIN_MODULES
  handtrack_mesh handtrack_dataset handtrack_learn_train handtrack_train
  handtrack_eval)

file(WRITE ${PROJECT_BINARY_DIR}/handtrack_shared.cc
  "// The shared libraries' code is their modules' static libraries.\n")

function(handtrack_shared_library name export_name)
  add_library(${name} SHARED ${PROJECT_BINARY_DIR}/handtrack_shared.cc)
  # Every object of the modules, then the modules again for what they link.
  set(archives)
  foreach(m ${ARGN})
    list(APPEND archives $<TARGET_FILE:${m}>)
  endforeach()
  target_link_libraries(${name}
    PRIVATE -Wl,--whole-archive ${archives} -Wl,--no-whole-archive ${ARGN}
    INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_include_directories(${name} INTERFACE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${name} INTERFACE cxx_std_20)
  set_target_properties(${name} PROPERTIES
    EXPORT_NAME ${export_name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
endfunction()

handtrack_shared_library(handtrack_runtime runtime ${HANDTRACK_RUNTIME_MODULES})
handtrack_shared_library(handtrack_toolchain toolchain
  ${HANDTRACK_RUNTIME_MODULES} ${HANDTRACK_TOOLCHAIN_MODULES})

install(TARGETS handtrack_runtime handtrack_toolchain
  EXPORT handtrackTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/lib/handtrack
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h"
  PATTERN "*_test.h" EXCLUDE PATTERN "test_*.h" EXCLUDE)
install(TARGETS handtrack-mesh handtrack-render handtrack-sample-poses
  handtrack-generate handtrack-make-benchmark handtrack-train handtrack-bench
  handtrack-calibrate handtrack-track handtrack-convert
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The data the tools and the runtime look up (io/data_path.h).
set(HANDTRACK_DATA_DEST ${CMAKE_INSTALL_DATADIR}/handtrack)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs ${PROJECT_SOURCE_DIR}/protoposes
  DESTINATION ${HANDTRACK_DATA_DEST})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models
  DESTINATION ${HANDTRACK_DATA_DEST}
  PATTERN "*.csv" EXCLUDE)

install(EXPORT handtrackTargets NAMESPACE handtrack::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/handtrack)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/handtrackConfig.cmake.in
  ${PROJECT_BINARY_DIR}/handtrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/handtrack
  PATH_VARS HANDTRACK_DATA_DEST)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/handtrackConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/handtrackConfig.cmake
  ${PROJECT_BINARY_DIR}/handtrackConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/handtrack)
