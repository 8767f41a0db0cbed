handtrack_add_library(NAME geometry
  SOURCES camera.cc convex_hull.cc rotation.cc rotation_bins.cc
  PUBLIC_LIBS handtrack_util Eigen3::Eigen)
handtrack_add_test(NAME geometry/camera SOURCES camera_test.cc LIBS handtrack_geometry)
handtrack_add_test(NAME geometry/rotation SOURCES rotation_test.cc LIBS handtrack_geometry)
handtrack_add_test(NAME geometry/rotation_bins SOURCES rotation_bins_test.cc LIBS handtrack_geometry)
handtrack_add_test(NAME geometry/convex_hull SOURCES convex_hull_test.cc LIBS handtrack_geometry)
