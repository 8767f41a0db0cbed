#include "handtrack/util/isolate.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

namespace handtrack {
namespace {

using Status = IsolatedResult::Status;

TEST(IsolateTest, WorkThatReturnsIsOk) {
  EXPECT_EQ(RunIsolated([] {}, 30).status, Status::kOk);
}

TEST(IsolateTest, AnExceptionComesBackAsItsMessage) {
  const IsolatedResult r =
      RunIsolated([] { throw std::runtime_error("bad header"); }, 30);
  EXPECT_EQ(r.status, Status::kFailed);
  EXPECT_EQ(r.message, "bad header");
}

TEST(IsolateTest, ACrashIsTheChildsNotTheCallers) {
  IsolatedResult r = RunIsolated([] { std::abort(); }, 30);
  EXPECT_EQ(r.status, Status::kCrashed);
  EXPECT_NE(r.message.find("signal 6"), std::string::npos) << r.message;
  // Under ASan a SIGSEGV is a sanitizer report; either way, a crash.
  r = RunIsolated([] { std::raise(SIGSEGV); }, 30);
  EXPECT_EQ(r.status, Status::kCrashed) << r.message;
  r = RunIsolated([] { std::exit(7); }, 30);
  EXPECT_EQ(r.status, Status::kCrashed);
  EXPECT_EQ(r.message, "exit code 7");
}

TEST(IsolateTest, AHangIsKilledAtTheTimeLimit) {
  const IsolatedResult r = RunIsolated(
      [] {
        for (;;) pause();
      },
      0.3);
  EXPECT_EQ(r.status, Status::kTimedOut);
  EXPECT_NE(r.message.find("0.3 s"), std::string::npos) << r.message;
}

TEST(IsolateTest, TheChildChangesNothingOfTheCaller) {
  int value = 1;
  EXPECT_EQ(RunIsolated([&] { value = 2; }, 30).status, Status::kOk);
  EXPECT_EQ(value, 1);
}

// True once `pid` has ended (gone, or a zombie nobody reaps).
bool Ended(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;
  const size_t paren = line.rfind(')');
  return paren == std::string::npos || paren + 2 >= line.size() ||
         line[paren + 2] == 'Z' || line[paren + 2] == 'X';
}

TEST(IsolateTest, TheChildEndsWithItsParent) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t parent = fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    RunIsolated(
        [&] {
          const pid_t self = getpid();
          if (write(fds[1], &self, sizeof self) != sizeof self) return;
          for (;;) pause();
        },
        0);
    _exit(0);
  }
  close(fds[1]);
  pid_t child = 0;
  ASSERT_EQ(read(fds[0], &child, sizeof child), ssize_t(sizeof child));
  close(fds[0]);
  EXPECT_FALSE(Ended(child));
  kill(parent, SIGKILL);
  waitpid(parent, nullptr, 0);
  for (int i = 0; i < 1000 && !Ended(child); ++i) usleep(10000);
  EXPECT_TRUE(Ended(child));
}

}  // namespace
}  // namespace handtrack
