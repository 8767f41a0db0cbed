handtrack_add_library(NAME image
  SOURCES depth_image.cc
  PUBLIC_LIBS handtrack_geometry)
handtrack_add_test(NAME image/depth_image SOURCES depth_image_test.cc LIBS handtrack_image)
