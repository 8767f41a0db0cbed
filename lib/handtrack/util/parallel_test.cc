#include "handtrack/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnceWithValidThreadIndex) {
  for (int threads : {1, 2, 4}) {
    std::vector<std::atomic<int>> visits(1000);
    std::atomic<bool> bad_thread{false};
    const int n = NumThreads(threads);
    ParallelFor(0, 1000, threads, [&](long i, int t) {
      visits[i]++;
      if (t < 0 || t >= n) bad_thread = true;
    });
    for (auto& v : visits) EXPECT_EQ(v.load(), 1);
    EXPECT_FALSE(bad_thread.load());
  }
}

TEST(ParallelFor, EmptyRangeDoesNothing) {
  int calls = 0;
  ParallelFor(5, 5, 2, [&](long, int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, RejectsNegativeThreadCount) {
  EXPECT_THROW(NumThreads(-1), Error);
}

}  // namespace
}  // namespace handtrack
