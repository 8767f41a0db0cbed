handtrack_add_library(NAME util
  SOURCES error.cc file_util.cc hdf5_check.cc isolate.cc logging.cc output.cc memory.cc parallel.cc
          random.cc version.cc
  PUBLIC_LIBS TBB::tbb Threads::Threads
  PRIVATE_LIBS hdf5::hdf5)
set_source_files_properties(version.cc PROPERTIES
  COMPILE_DEFINITIONS HANDTRACK_VERSION="${PROJECT_VERSION}")
handtrack_add_test(NAME util/parallel SOURCES parallel_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/random SOURCES random_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/file_util SOURCES file_util_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/memory SOURCES memory_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/output SOURCES output_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/isolate SOURCES isolate_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/hdf5_check SOURCES hdf5_check_test.cc
  LIBS handtrack_util hdf5::hdf5)
if(TARGET test_util_hdf5_check)
  target_compile_definitions(test_util_hdf5_check PRIVATE
    HANDTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
