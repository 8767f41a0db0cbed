# The tracking runtime: RoI extraction, model fitter, tracker. Links the
# reinitializer's runtime only, never training code or the dataset module.
handtrack_add_library(NAME track
  SOURCES roi.cc model_fitter.cc surface_terms.cc tracker.cc calibration.cc
  PUBLIC_LIBS handtrack_optim handtrack_render handtrack_reinit handtrack_learn handtrack_hand handtrack_image handtrack_geometry handtrack_util)
handtrack_add_test(NAME track/roi SOURCES roi_test.cc LIBS handtrack_track handtrack_train handtrack_dataset handtrack_io handtrack_render handtrack_mesh)
handtrack_add_test(NAME track/model_fitter SOURCES model_fitter_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render handtrack_mesh)
handtrack_add_test(NAME track/tracker SOURCES tracker_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render handtrack_mesh)
handtrack_add_test(NAME track/options_json SOURCES options_json_test.cc LIBS handtrack_track handtrack_train handtrack_io)
handtrack_add_test(NAME track/calibration SOURCES calibration_test.cc LIBS handtrack_track handtrack_dataset handtrack_io handtrack_render handtrack_mesh)
