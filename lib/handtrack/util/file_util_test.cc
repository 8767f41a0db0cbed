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

namespace handtrack {
namespace {

TEST(WriteDirectoryAtomically, ReplacesOnSuccessAndLeavesNothingOnError) {
  const fs::path root = fs::temp_directory_path() / "handtrack_dir_atomic_test";
  fs::remove_all(root);
  const fs::path dir = root / "out";
  WriteDirectoryAtomically(dir, false, [](const fs::path& tmp) {
    WriteTextFile(tmp / "a.txt", "first");
  });
  EXPECT_EQ(ReadTextFile(dir / "a.txt"), "first");
  EXPECT_THROW(WriteDirectoryAtomically(dir, true,
                                        [](const fs::path& tmp) {
                                          WriteTextFile(tmp / "b.txt", "x");
                                          HT_THROW("failed");
                                        }),
               Error);
  EXPECT_EQ(ReadTextFile(dir / "a.txt"), "first");  // the old one survives
  int entries = 0;
  for (const auto& e : fs::directory_iterator(root)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // no temporary left
  // Without overwrite an existing folder is refused; with it, replaced.
  EXPECT_THROW(WriteDirectoryAtomically(dir, false, [](const fs::path&) {}),
               Error);
  WriteDirectoryAtomically(dir, true, [](const fs::path& tmp) {
    WriteTextFile(tmp / "c.txt", "second");
  });
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_EQ(ReadTextFile(dir / "c.txt"), "second");
  fs::remove_all(root);
}

}  // namespace
}  // namespace handtrack
