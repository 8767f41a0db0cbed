# Shared option-handling for the command-line tools.
add_library(handtrack_app_common STATIC common/app_main.cc)
target_include_directories(handtrack_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(handtrack_app_common PUBLIC handtrack_util cxxopts::cxxopts)
target_compile_options(handtrack_app_common PRIVATE ${HANDTRACK_WARNINGS})

handtrack_add_app(NAME handtrack-mesh SOURCES handtrack-mesh/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_hand nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-render SOURCES handtrack-render/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_render nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-sample-poses SOURCES handtrack-sample-poses/main.cc
  LIBS handtrack_app_common handtrack_io handtrack_hand)
handtrack_add_app(NAME handtrack-generate SOURCES handtrack-generate/main.cc
  LIBS handtrack_app_common handtrack_dataset handtrack_io nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-make-benchmark SOURCES handtrack-make-benchmark/main.cc
  LIBS handtrack_app_common handtrack_dataset handtrack_io)
handtrack_add_app(NAME handtrack-train SOURCES handtrack-train/main.cc
  LIBS handtrack_app_common handtrack_track handtrack_dataset handtrack_io nlohmann_json::nlohmann_json)
handtrack_add_app(NAME handtrack-bench SOURCES handtrack-bench/main.cc
  LIBS handtrack_app_common handtrack_track handtrack_dataset handtrack_io handtrack_hand nlohmann_json::nlohmann_json)
