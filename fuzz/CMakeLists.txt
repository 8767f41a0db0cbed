# libFuzzer targets, one per file loader (HANDTRACK_FUZZ, clang only; run
# them with scripts/fuzz.sh, docs/reliability.md). The libraries are built
# with -fsanitize=fuzzer-no-link,address,undefined (cmake/Sanitizers.cmake).

# handtrack_add_fuzzer(NAME LIBS ...) builds fuzz/NAME_fuzzer.cc as
# bin/fuzz/NAME_fuzzer.
function(handtrack_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  set(target ${name}_fuzzer)
  add_executable(${target} ${target}.cc)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${HANDTRACK_WARNINGS}
                                           -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                             ${PROJECT_BINARY_DIR}/bin/fuzz)
  list(APPEND HANDTRACK_FUZZERS ${target})
  set(HANDTRACK_FUZZERS ${HANDTRACK_FUZZERS} PARENT_SCOPE)
endfunction()

set(HANDTRACK_FUZZERS)
handtrack_add_fuzzer(depth_png LIBS handtrack_io)
handtrack_add_fuzzer(depth_exr LIBS handtrack_io)
handtrack_add_fuzzer(camera_yaml LIBS handtrack_io)
handtrack_add_fuzzer(hand_shape_yaml LIBS handtrack_io)
handtrack_add_fuzzer(rig_map_yaml LIBS handtrack_io)
handtrack_add_fuzzer(joint_limits_yaml LIBS handtrack_io)
handtrack_add_fuzzer(protopose_yaml LIBS handtrack_io)
handtrack_add_fuzzer(pose_json LIBS handtrack_io)
handtrack_add_fuzzer(frame_source_h5 LIBS handtrack_io)
handtrack_add_fuzzer(mat_file LIBS handtrack_io)
handtrack_add_fuzzer(msra_bin LIBS handtrack_public_datasets)
handtrack_add_fuzzer(joint_map_yaml LIBS handtrack_public_datasets)
handtrack_add_fuzzer(glb_mesh LIBS handtrack_hand)
handtrack_add_fuzzer(training_set LIBS handtrack_dataset)
handtrack_add_fuzzer(synthetic_benchmark LIBS handtrack_dataset)
handtrack_add_fuzzer(fingerpaint_benchmark LIBS handtrack_dataset)
handtrack_add_fuzzer(reinit_model LIBS handtrack_reinit)
# Builds every fuzz target (and only the libraries they need).
add_custom_target(fuzzers DEPENDS ${HANDTRACK_FUZZERS})
