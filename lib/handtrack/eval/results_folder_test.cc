#include "handtrack/eval/results_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("handtrack_results_folder_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(ResultsFolder, FreshRunIsRenamedOnSuccess) {
  const fs::path out = FreshDir("success") / "res";
  const ResultsFolder folder(out, /*resume=*/false);
  EXPECT_EQ(folder.work(), fs::path(out.string() + ".partial"));
  folder.Write([&] {
    folder.WriteConfig({{"a", 1}});
    std::ofstream(folder.work() / "x.csv") << "1\n";
  });
  EXPECT_TRUE(fs::exists(out / "config.json"));
  EXPECT_TRUE(fs::exists(out / "x.csv"));
  EXPECT_FALSE(fs::exists(folder.work()));
  EXPECT_THROW(ResultsFolder(out, false), Error);
}

TEST(ResultsFolder, FailedFreshRunLeavesNothing) {
  const fs::path out = FreshDir("failure") / "res";
  const ResultsFolder folder(out, false);
  EXPECT_THROW(folder.Write([&] {
    std::ofstream(folder.work() / "x.csv") << "1\n";
    HT_THROW("bad input");
  }),
               Error);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(folder.work()));
}

TEST(ResultsFolder, ResumeNeedsTheSameSettings) {
  const fs::path out = FreshDir("resume") / "res";
  const fs::path work = out.string() + ".partial";
  fs::create_directories(work);
  std::ofstream(work / "config.json") << R"({"a": 1})";
  // An interrupted run is only continued with --resume.
  EXPECT_THROW(ResultsFolder(out, false), Error);
  const ResultsFolder folder(out, true);
  EXPECT_THROW(folder.WriteConfig({{"a", 2}}), Error);
  // A failed resumed run keeps its work folder for the next try.
  EXPECT_THROW(folder.Write([] { HT_THROW("killed"); }), Error);
  EXPECT_TRUE(fs::exists(work / "config.json"));
  folder.Write([&] { folder.WriteConfig({{"a", 1}}); });
  EXPECT_TRUE(fs::exists(out / "config.json"));
}

}  // namespace
}  // namespace handtrack
