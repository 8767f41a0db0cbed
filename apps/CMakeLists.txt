# Shared option-handling for the command-line tools.
add_library(handtrack_app_common STATIC common/app_main.cc)
target_include_directories(handtrack_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(handtrack_app_common PUBLIC handtrack_util cxxopts::cxxopts)
target_compile_options(handtrack_app_common PRIVATE ${HANDTRACK_WARNINGS})
# The tracker's flags and --config, for the tools that track or fit.
add_library(handtrack_app_tracker STATIC common/tracker_flags.cc)
target_link_libraries(handtrack_app_tracker PUBLIC handtrack_app_common handtrack_track handtrack_io)
target_compile_options(handtrack_app_tracker PRIVATE ${HANDTRACK_WARNINGS})

handtrack_add_app(NAME handtrack-mesh SOURCES handtrack-mesh/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_mesh handtrack_hand nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-render SOURCES handtrack-render/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_render nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-sample-poses SOURCES handtrack-sample-poses/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_hand)
handtrack_add_app(NAME handtrack-generate SOURCES handtrack-generate/main.cc
  LIBS handtrack_app_common handtrack_dataset handtrack_io handtrack_mesh nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-make-benchmark SOURCES handtrack-make-benchmark/main.cc
  LIBS handtrack_app_common handtrack_dataset handtrack_io handtrack_mesh)
handtrack_add_app(NAME handtrack-train SOURCES handtrack-train/main.cc
  LIBS handtrack_app_common handtrack_train handtrack_reinit handtrack_dataset handtrack_io nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-bench
  SOURCES handtrack-bench/main.cc handtrack-bench/reinit.cc
          handtrack-bench/segmenter.cc handtrack-bench/track.cc
          handtrack-bench/speed.cc handtrack-bench/synthetic.cc
          handtrack-bench/fingerpaint.cc handtrack-bench/foreign.cc
          handtrack-bench/sequence_input.cc handtrack-bench/dataset.cc
  LIBS handtrack_app_tracker handtrack_eval handtrack_dataset
       handtrack_public_datasets nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-convert SOURCES handtrack-convert/main.cc
  LIBS handtrack_app_common handtrack_public_datasets)
handtrack_add_app(NAME handtrack-calibrate SOURCES handtrack-calibrate/main.cc
  LIBS handtrack_app_tracker handtrack_track handtrack_io)
# With OpenCV's videoio (when the OpenCV of cmake/Dependencies.cmake has it)
# for --video; without it, --video is an error.
handtrack_add_app(NAME handtrack-track
  SOURCES handtrack-track/main.cc handtrack-track/track_run.cc
          handtrack-track/overlay.cc handtrack-track/track_output.cc
          handtrack-track/video.cc
  LIBS handtrack_app_tracker handtrack_track handtrack_io
       handtrack_public_datasets
       nlohmann_json::nlohmann_json hdf5::hdf5_cpp hdf5::hdf5
       $<$<TARGET_EXISTS:opencv_videoio>:opencv_videoio>)
target_compile_definitions(handtrack-track PRIVATE
  $<$<TARGET_EXISTS:opencv_videoio>:HANDTRACK_HAVE_VIDEOIO>)
