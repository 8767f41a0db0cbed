handtrack_add_library(NAME eval
  SOURCES metrics.cc
  PUBLIC_LIBS handtrack_util Eigen3::Eigen)
handtrack_add_test(NAME eval/metrics SOURCES metrics_test.cc LIBS handtrack_eval)
