handtrack_add_library(NAME optim
  SOURCES pso.cc levenberg_marquardt.cc
  PUBLIC_LIBS handtrack_util Eigen3::Eigen)
handtrack_add_test(NAME optim/pso SOURCES pso_test.cc LIBS handtrack_optim)
handtrack_add_test(NAME optim/levenberg_marquardt
  SOURCES levenberg_marquardt_test.cc LIBS handtrack_optim)
