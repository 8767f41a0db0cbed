# The reinitializer's runtime: model, inference, pose sampling, model IO.
handtrack_add_library(NAME reinit
  SOURCES rotation_frame.cc predictors.cc segmenter.cc layer1.cc layer2.cc
          pose_distribution.cc reinit_model.cc model_io.cc
  PUBLIC_LIBS handtrack_learn handtrack_hand handtrack_image handtrack_geometry handtrack_util
  PRIVATE_LIBS hdf5::hdf5_cpp hdf5::hdf5 nlohmann_json::nlohmann_json)
handtrack_add_test(NAME reinit/segmenter SOURCES segmenter_test.cc LIBS handtrack_train handtrack_reinit handtrack_dataset handtrack_io handtrack_mesh)
handtrack_add_test(NAME reinit/reinit_model SOURCES reinit_model_test.cc LIBS handtrack_train handtrack_reinit handtrack_dataset handtrack_io handtrack_render handtrack_mesh hdf5::hdf5_cpp hdf5::hdf5)
