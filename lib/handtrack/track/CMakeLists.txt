handtrack_add_library(NAME track
  SOURCES segmenter.cc reinitializer.cc reinitializer_io.cc
  PUBLIC_LIBS handtrack_learn handtrack_hand handtrack_image handtrack_geometry handtrack_util
  PRIVATE_LIBS handtrack_dataset hdf5::hdf5_cpp hdf5::hdf5 nlohmann_json::nlohmann_json)
handtrack_add_test(NAME track/segmenter SOURCES segmenter_test.cc LIBS handtrack_track handtrack_dataset handtrack_io)
handtrack_add_test(NAME track/reinitializer SOURCES reinitializer_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render)
