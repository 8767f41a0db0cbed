handtrack_add_library(NAME dataset
  SOURCES training_set.cc generator.cc synthetic_benchmark.cc
          fingerpaint_benchmark.cc
  PUBLIC_LIBS handtrack_render handtrack_io handtrack_hand handtrack_image handtrack_util
  PRIVATE_LIBS hdf5::hdf5_cpp hdf5::hdf5 nlohmann_json::nlohmann_json)
# HDF5: the test damages training sets in place.
handtrack_add_test(NAME dataset/generator SOURCES generator_test.cc LIBS handtrack_dataset handtrack_io handtrack_mesh
  hdf5::hdf5_cpp hdf5::hdf5)
handtrack_add_test(NAME dataset/synthetic_benchmark SOURCES synthetic_benchmark_test.cc LIBS handtrack_dataset handtrack_io handtrack_mesh)
handtrack_add_test(NAME dataset/fingerpaint_benchmark SOURCES fingerpaint_benchmark_test.cc LIBS handtrack_dataset handtrack_io handtrack_mesh)
