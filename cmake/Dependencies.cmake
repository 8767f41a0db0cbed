# Every find_package of the project lives here. All come from Debian packages
# (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)                      # Eigen3::Eigen
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)  # ${OpenCV_LIBS}
find_package(assimp REQUIRED)                                    # assimp::assimp
find_package(OpenEXR REQUIRED CONFIG)                            # OpenEXR::OpenEXR
find_package(Imath REQUIRED CONFIG)                              # Imath::Imath
find_package(TBB REQUIRED CONFIG)                                # TBB::tbb
if(HANDTRACK_WITH_EGL)
  find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)            # OpenGL::EGL OpenGL::OpenGL
endif()
find_package(HDF5 REQUIRED COMPONENTS C CXX)                     # hdf5::hdf5 hdf5::hdf5_cpp
find_package(cxxopts REQUIRED)                                   # cxxopts::cxxopts
find_package(yaml-cpp REQUIRED)                                  # yaml-cpp
find_package(nlohmann_json 3 REQUIRED)                           # nlohmann_json::nlohmann_json
find_package(meshoptimizer REQUIRED CONFIG)                    # meshoptimizer::meshoptimizer
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)            # ZLIB::ZLIB (MAT-files, io/mat_file.h)

# OpenVDB: Debian's FindOpenVDB.cmake insists on Boost.Iostreams, which only
# its file I/O needs; we use the in-memory level-set tools, so link directly.
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(OPENVDB_LIBRARY openvdb REQUIRED)
add_library(handtrack_openvdb INTERFACE)
target_include_directories(handtrack_openvdb SYSTEM INTERFACE ${OPENVDB_INCLUDE_DIR})
target_link_libraries(handtrack_openvdb INTERFACE ${OPENVDB_LIBRARY} TBB::tbb Imath::Imath)

if(HANDTRACK_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(HANDTRACK_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
