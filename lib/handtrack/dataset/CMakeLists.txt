handtrack_add_library(NAME dataset
  SOURCES training_set.cc generator.cc
  PUBLIC_LIBS handtrack_render handtrack_hand handtrack_image handtrack_util
  PRIVATE_LIBS hdf5::hdf5_cpp hdf5::hdf5)
handtrack_add_test(NAME dataset/generator SOURCES generator_test.cc LIBS handtrack_dataset handtrack_io)
