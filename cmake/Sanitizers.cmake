# HANDTRACK_SANITIZE and HANDTRACK_FUZZ: compile and link flags for every
# target of the build (docs/reliability.md).
if(HANDTRACK_SANITIZE AND HANDTRACK_FUZZ)
  message(FATAL_ERROR "HANDTRACK_SANITIZE and HANDTRACK_FUZZ are exclusive "
                      "(HANDTRACK_FUZZ already builds with ASan and UBSan)")
endif()

# Errors, not warnings, from UBSan; frame pointers for readable stacks.
set(HANDTRACK_SANITIZER_FLAGS -fsanitize=address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

if(HANDTRACK_SANITIZE)
  add_compile_options(${HANDTRACK_SANITIZER_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()

if(HANDTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HANDTRACK_FUZZ needs clang (libFuzzer): configure "
                        "with CC=clang CXX=clang++ (scripts/fuzz.sh does)")
  endif()
  # Libraries get coverage instrumentation without libFuzzer's main; the
  # fuzz targets themselves link -fsanitize=fuzzer (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link ${HANDTRACK_SANITIZER_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()
