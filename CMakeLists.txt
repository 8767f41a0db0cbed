cmake_minimum_required(VERSION 3.22)
# FindHDF5 needs C enabled.
project(handtrack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HANDTRACK_BUILD_TESTS "Build unit and end-to-end tests" ON)
option(HANDTRACK_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(HANDTRACK_WERROR "Treat warnings as errors" OFF)
# The CPU renderer is always built; without EGL the egl backend is an error
# at run time and "auto" picks cpu.
option(HANDTRACK_WITH_EGL "Build the EGL/OpenGL render backend" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer for everything built
# (scripts/test.sh --sanitize; docs/reliability.md).
option(HANDTRACK_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# libFuzzer targets of every file loader in fuzz/ (clang only;
# scripts/fuzz.sh). Instruments the libraries for coverage, ASan and UBSan.
option(HANDTRACK_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)

include(cmake/Dependencies.cmake)
include(cmake/HandtrackHelpers.cmake)
include(cmake/Sanitizers.cmake)

if(HANDTRACK_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

add_subdirectory(lib/handtrack)
add_subdirectory(apps)
add_subdirectory(python)
if(HANDTRACK_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(HANDTRACK_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(HANDTRACK_FUZZ)
  add_subdirectory(fuzz)
endif()
include(cmake/Install.cmake)
