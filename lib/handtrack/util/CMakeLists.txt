handtrack_add_library(NAME util
  SOURCES error.cc file_util.cc logging.cc output.cc memory.cc parallel.cc random.cc version.cc
  PUBLIC_LIBS TBB::tbb Threads::Threads)
set_source_files_properties(version.cc PROPERTIES
  COMPILE_DEFINITIONS HANDTRACK_VERSION="${PROJECT_VERSION}")
handtrack_add_test(NAME util/parallel SOURCES parallel_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/random SOURCES random_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/file_util SOURCES file_util_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/memory SOURCES memory_test.cc LIBS handtrack_util)
handtrack_add_test(NAME util/output SOURCES output_test.cc LIBS handtrack_util)
