handtrack_add_library(NAME track
  SOURCES segmenter.cc
  PUBLIC_LIBS handtrack_learn handtrack_hand handtrack_image handtrack_util)
handtrack_add_test(NAME track/segmenter SOURCES segmenter_test.cc LIBS handtrack_track handtrack_dataset handtrack_io)
