# Generic learners: model types, evaluation and IO (handtrack_learn, linked
# by the runtime) apart from their trainers (handtrack_learn_train:
# ferns_train.cc and the header-only forest_train.h / jungle_train.h).
handtrack_add_library(NAME learn
  SOURCES convnet.cc depth_feature.cc forest.cc forest_io.cc ferns.cc h5_util.cc
  PUBLIC_LIBS handtrack_image handtrack_util
  PRIVATE_LIBS hdf5::hdf5_cpp hdf5::hdf5)
handtrack_add_library(NAME learn_train
  SOURCES convnet_train.cc ferns_train.cc
  PUBLIC_LIBS handtrack_learn handtrack_util)
handtrack_add_test(NAME learn/forest SOURCES forest_test.cc LIBS handtrack_learn_train handtrack_dataset handtrack_io hdf5::hdf5_cpp hdf5::hdf5 handtrack_mesh)
handtrack_add_test(NAME learn/ferns SOURCES ferns_test.cc LIBS handtrack_learn_train handtrack_dataset handtrack_io handtrack_mesh)
handtrack_add_test(NAME learn/convnet SOURCES convnet_test.cc LIBS handtrack_learn_train handtrack_dataset handtrack_io hdf5::hdf5_cpp hdf5::hdf5 handtrack_mesh)
