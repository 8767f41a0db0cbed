handtrack_add_library(NAME optim
  SOURCES pso.cc
  PUBLIC_LIBS handtrack_util Eigen3::Eigen)
handtrack_add_test(NAME optim/pso SOURCES pso_test.cc LIBS handtrack_optim)
