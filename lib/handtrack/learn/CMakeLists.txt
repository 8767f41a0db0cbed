handtrack_add_library(NAME learn
  SOURCES depth_feature.cc forest.cc
  PUBLIC_LIBS handtrack_image handtrack_util)
handtrack_add_test(NAME learn/forest SOURCES forest_test.cc LIBS handtrack_learn handtrack_dataset handtrack_io)
