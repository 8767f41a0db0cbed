#include "handtrack/util/isolate.h"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <stdexcept>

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

}  // namespace
}  // namespace handtrack
