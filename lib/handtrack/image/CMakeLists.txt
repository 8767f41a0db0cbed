handtrack_add_library(NAME image
  SOURCES depth_image.cc sensor_noise.cc
  PUBLIC_LIBS handtrack_geometry)
handtrack_add_test(NAME image/depth_image SOURCES depth_image_test.cc LIBS handtrack_image)
handtrack_add_test(NAME image/sensor_noise SOURCES sensor_noise_test.cc LIBS handtrack_image)
