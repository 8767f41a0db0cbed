handtrack_add_library(NAME track
  SOURCES segmenter.cc reinitializer.cc reinitializer_io.cc roi.cc model_fitter.cc tracker.cc
  PUBLIC_LIBS handtrack_optim handtrack_render handtrack_learn handtrack_hand handtrack_image handtrack_geometry handtrack_util
  PRIVATE_LIBS handtrack_dataset hdf5::hdf5_cpp hdf5::hdf5 nlohmann_json::nlohmann_json)
handtrack_add_test(NAME track/segmenter SOURCES segmenter_test.cc LIBS handtrack_track handtrack_dataset handtrack_io)
handtrack_add_test(NAME track/reinitializer SOURCES reinitializer_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render)
handtrack_add_test(NAME track/roi SOURCES roi_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render)
handtrack_add_test(NAME track/model_fitter SOURCES model_fitter_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render)
handtrack_add_test(NAME track/tracker SOURCES tracker_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render)
