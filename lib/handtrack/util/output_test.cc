#include "handtrack/util/output.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "handtrack/util/error.h"
#include "handtrack/util/file_util.h"

namespace handtrack {
namespace {
namespace fs = std::filesystem;

class OutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("handtrack_output_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ClearRegisteredInputs();
  }
  void TearDown() override {
    ClearRegisteredInputs();
    fs::remove_all(dir_);
  }
  std::vector<std::string> Entries(const fs::path& d) const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(d)) {
      names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }
  std::string ErrorOf(const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(OutputTest, FileAppearsOnlyOnCommit) {
  const fs::path target = dir_ / "a.h5";
  {
    OutputFile out(target);
    EXPECT_EQ(out.temporary().parent_path(), dir_);
    EXPECT_EQ(out.temporary().extension(), ".h5");  // writers pick by it
    WriteWholeFile(out.temporary(), "data");
    EXPECT_FALSE(fs::exists(target));
    out.Commit();
  }
  EXPECT_EQ(ReadTextFile(target), "data");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"a.h5"});
  {
    OutputFile out(target);
    WriteWholeFile(out.temporary(), "half");
  }  // not committed: the old file stays, the temporary goes
  EXPECT_EQ(ReadTextFile(target), "data");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"a.h5"});
}

TEST_F(OutputTest, CommitWithoutWrittenFileFails) {
  OutputFile out(dir_ / "never.txt");
  EXPECT_NE(ErrorOf([&] { out.Commit(); }).find("produced no file"),
            std::string::npos);
  EXPECT_TRUE(Entries(dir_).empty());
}

TEST_F(OutputTest, RefusesDirectoryAndInputTargets) {
  fs::create_directories(dir_ / "sub");
  EXPECT_NE(
      ErrorOf([&] { OutputFile out(dir_ / "sub"); }).find("is a directory"),
      std::string::npos);
  WriteTextFile(dir_ / "in.txt", "input");
  RegisterInput(dir_ / "in.txt");
  EXPECT_NE(ErrorOf([&] {
              OutputFile out(dir_ / "in.txt");
            }).find("is an input of this run"),
            std::string::npos);
  // The same file by another spelling.
  EXPECT_NE(ErrorOf([&] {
              OutputFile out(dir_ / "sub" / ".." / "in.txt");
            }).find("is an input"),
            std::string::npos);
  // A folder output that would swallow an input.
  EXPECT_NE(
      ErrorOf([&] { CheckOutputDirectory(dir_, true); }).find("is an input"),
      std::string::npos);
  EXPECT_EQ(ReadTextFile(dir_ / "in.txt"), "input");
}

TEST_F(OutputTest, DirectoryNeverReplacesAFolderItDidNotWrite) {
  const fs::path target = dir_ / "bench";
  fs::create_directories(target);
  WriteTextFile(target / "mine.txt", "user data");
  // Exists: refused without --overwrite, and with it (no manifest).
  EXPECT_NE(
      ErrorOf([&] { OutputDirectory out(target, false); }).find("--overwrite"),
      std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              OutputDirectory out(target, true);
            }).find("not written by a handtrack tool"),
            std::string::npos);
  EXPECT_EQ(ReadTextFile(target / "mine.txt"), "user data");
  // A file where a folder is expected.
  WriteTextFile(dir_ / "file", "x");
  EXPECT_NE(ErrorOf([&] {
              OutputDirectory out(dir_ / "file", true);
            }).find("a file of that name exists"),
            std::string::npos);
  EXPECT_EQ(ReadTextFile(dir_ / "file"), "x");
}

TEST_F(OutputTest, OverwriteReplacesOnlyWhatTheToolWrote) {
  const fs::path target = dir_ / "bench";
  WriteDirectoryAtomically(target, false, [](const fs::path& tmp) {
    fs::create_directories(tmp / "frames");
    WriteTextFile(tmp / "frames" / "0.png", "a");
  });
  EXPECT_TRUE(fs::exists(target / kOutputManifest));
  WriteDirectoryAtomically(target, true, [](const fs::path& tmp) {
    WriteTextFile(tmp / "b.txt", "b");
  });
  EXPECT_FALSE(fs::exists(target / "frames"));
  EXPECT_EQ(ReadTextFile(target / "b.txt"), "b");
  // The user adds a file: now the folder is not the tool's alone.
  WriteTextFile(target / "notes.txt", "mine");
  EXPECT_NE(
      ErrorOf([&] { OutputDirectory out(target, true); }).find("notes.txt"),
      std::string::npos);
  EXPECT_EQ(ReadTextFile(target / "notes.txt"), "mine");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"bench"});
}

TEST_F(OutputTest, OutputSetRenamesAllOrNothing) {
  {
    OutputSet set;
    OutputFile& a = set.AddFile(dir_ / "a.txt");
    set.AddFile(dir_ / "b.txt");  // never written
    WriteWholeFile(a.temporary(), "a");
    EXPECT_THROW(set.CommitAll(), Error);
  }
  EXPECT_TRUE(Entries(dir_).empty());
  // A folder whose target became a file meanwhile: neither it nor the
  // written file appears; then both together.
  {
    OutputSet set;
    OutputDirectory& d = set.AddDirectory(dir_ / "ov", false);
    WriteWholeFile(d.temporary() / "x.txt", "x");
    WriteWholeFile(set.AddFile(dir_ / "a.txt").temporary(), "a");
    WriteWholeFile(dir_ / "ov", "in the way");
    EXPECT_THROW(set.CommitAll(), Error);
  }
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"ov"});
  EXPECT_EQ(ReadTextFile(dir_ / "ov"), "in the way");
  fs::remove(dir_ / "ov");
  {
    OutputSet set;
    OutputDirectory& d = set.AddDirectory(dir_ / "ov", false);
    WriteWholeFile(d.temporary() / "x.txt", "x");
    WriteWholeFile(set.AddFile(dir_ / "a.txt").temporary(), "a");
    set.CommitAll();
  }
  EXPECT_EQ(Entries(dir_), (std::vector<std::string>{"a.txt", "ov"}));
  EXPECT_EQ(ReadTextFile(dir_ / "ov" / "x.txt"), "x");
  fs::remove_all(dir_ / "ov");
  fs::remove(dir_ / "a.txt");
  OutputSet set;
  EXPECT_THROW(
      {
        set.AddFile(dir_ / "c.txt");
        set.AddFile(dir_ / "." / "c.txt");
      },
      Error);
}

TEST_F(OutputTest, StaleTemporariesOfDeadProcessesAreRemoved) {
  // A process that has exited: its PID is free.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  std::string tag;
  for (const char* c = host; *c && tag.size() < 32; ++c) {
    if (std::isalnum(static_cast<unsigned char>(*c)) || *c == '-') tag += *c;
  }
  const std::string dead = std::to_string(child);
  const fs::path stale_file = dir_ / (".x.tmp" + dead + "@" + tag + "_0.h5");
  const fs::path stale_dir = dir_ / (".bench.tmp" + dead + "@" + tag + "_3");
  const fs::path live =
      dir_ / (".y.tmp" + std::to_string(getppid()) + "@" + tag + "_0.h5");
  const fs::path other_host = dir_ / (".z.tmp" + dead + "@elsewhere_0.h5");
  for (const auto& p : {stale_file, live, other_host}) WriteTextFile(p, "x");
  fs::create_directories(stale_dir / "frames");
  WriteTextFile(dir_ / "keep.txt", "x");
  const auto removed = RemoveStaleTemporaries(dir_);
  EXPECT_EQ(removed.size(), 2u);
  EXPECT_FALSE(fs::exists(stale_file));
  EXPECT_FALSE(fs::exists(stale_dir));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other_host));
  EXPECT_TRUE(fs::exists(dir_ / "keep.txt"));
}

TEST_F(OutputTest, SignalRemovesTemporaries) {
  const pid_t child = fork();
  if (child == 0) {
    OutputFile file(dir_ / "a.txt");
    WriteWholeFile(file.temporary(), "half");
    OutputDirectory folder(dir_ / "d", false);
    fs::create_directories(folder.temporary() / "x" / "y");
    WriteWholeFile(folder.temporary() / "x" / "y" / "f", "half");
    raise(SIGTERM);
    _exit(0);  // not reached
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_TRUE(Entries(dir_).empty());
}

TEST_F(OutputTest, CheckWritableNamesTheProblem) {
  EXPECT_NO_THROW(CheckWritable(dir_ / "new" / "deeper" / "a.csv", "--csv"));
  EXPECT_FALSE(fs::exists(dir_ / "new"));  // nothing made
  WriteTextFile(dir_ / "plain", "x");
  EXPECT_NE(ErrorOf([&] {
              CheckWritable(dir_ / "plain" / "a.csv", "--csv");
            }).find("is not a directory"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf([&] { CheckWritable(dir_, "--csv"); }).find("is a directory"),
      std::string::npos);
  // /proc takes no new files, even from root.
  EXPECT_NE(ErrorOf([&] {
              CheckWritable("/proc/handtrack_x/v.mp4", "--video");
            }).find("cannot write in /proc"),
            std::string::npos);
}

}  // namespace
}  // namespace handtrack
