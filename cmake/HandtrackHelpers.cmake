set(HANDTRACK_WARNINGS -Wall -Wextra -Wno-unused-parameter)
# GCC 12 warns wrongly about std::string assignments of short literals once
# they are inlined (GCC bug 105329), e.g. from cxxopts.hpp's SplitInteger.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND HANDTRACK_WARNINGS -Wno-restrict)
endif()
if(HANDTRACK_WERROR)
  list(APPEND HANDTRACK_WARNINGS -Werror)
endif()

# handtrack_add_library(NAME module SOURCES ... PUBLIC_LIBS ... PRIVATE_LIBS ...)
# Creates the static library target handtrack_<module>.
function(handtrack_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(target handtrack_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
  target_compile_options(${target} PRIVATE ${HANDTRACK_WARNINGS})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Per-test time limit of unit tests, seconds; sanitized builds run 2-5x
# slower.
if(HANDTRACK_SANITIZE)
  set(HANDTRACK_TEST_TIMEOUT 900)
else()
  set(HANDTRACK_TEST_TIMEOUT 300)
endif()

# handtrack_add_test(NAME module/name SOURCES ... LIBS ...)
# Tests are registered as module/name so `ctest -R render/` selects a module.
function(handtrack_add_test)
  if(NOT HANDTRACK_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  string(REPLACE "/" "_" target "test_${ARG_NAME}")
  add_executable(${target} ${ARG_SOURCES})
  target_compile_options(${target} PRIVATE ${HANDTRACK_WARNINGS})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    HANDTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${ARG_NAME} COMMAND ${target})
  set_tests_properties(${ARG_NAME} PROPERTIES
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR} TIMEOUT ${HANDTRACK_TEST_TIMEOUT})
endfunction()

# handtrack_add_app(NAME handtrack-foo SOURCES ... LIBS ...)
function(handtrack_add_app)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_compile_options(${ARG_NAME} PRIVATE ${HANDTRACK_WARNINGS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} cxxopts::cxxopts)
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()
