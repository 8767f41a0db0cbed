#include "handtrack/util/file_util.h"

#include <gtest/gtest.h>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

TEST(WriteFileAtomically, LeavesNothingWhenWriterThrows) {
  const fs::path dir = fs::temp_directory_path() / "handtrack_file_util_test";
  fs::remove_all(dir);
  const fs::path target = dir / "out.txt";
  EXPECT_THROW(WriteFileAtomically(target,
                                   [](const fs::path& tmp) {
                                     WriteTextFile(tmp, "partial");
                                     HT_THROW("writer failed");
                                   }),
               Error);
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir));
  WriteTextFile(target, "hello");
  EXPECT_EQ(ReadTextFile(target), "hello");
  fs::remove_all(dir);
}

TEST(ReadTextFile, MissingFileNamesPath) {
  try {
    ReadTextFile("/nonexistent/handtrack.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/handtrack.txt"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace handtrack
