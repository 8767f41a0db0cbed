handtrack_add_library(NAME io
  SOURCES depth_io.cc config_io.cc pose_io.cc data_path.cc frame_source.cc
          options_json.cc mat_file.cc
  PUBLIC_LIBS handtrack_hand handtrack_image handtrack_util
              nlohmann_json::nlohmann_json
  PRIVATE_LIBS ${OpenCV_LIBS} OpenEXR::OpenEXR yaml-cpp
               hdf5::hdf5_cpp hdf5::hdf5 ZLIB::ZLIB)
target_compile_definitions(handtrack_io PRIVATE
  HANDTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
handtrack_add_test(NAME io/depth_io SOURCES depth_io_test.cc LIBS handtrack_io)
handtrack_add_test(NAME io/config_io SOURCES config_io_test.cc LIBS handtrack_io)
handtrack_add_test(NAME io/protoposes SOURCES protoposes_test.cc LIBS handtrack_io)
handtrack_add_test(NAME io/frame_source SOURCES frame_source_test.cc
  LIBS handtrack_io hdf5::hdf5_cpp hdf5::hdf5)
handtrack_add_test(NAME io/options_json SOURCES options_json_test.cc LIBS handtrack_io)
handtrack_add_test(NAME io/mat_file SOURCES mat_file_test.cc LIBS handtrack_io ZLIB::ZLIB)
