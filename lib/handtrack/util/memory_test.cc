#include "handtrack/util/memory.h"

#include <gtest/gtest.h>

#include <vector>

namespace handtrack {
namespace {

TEST(Memory, PeakGrowsWithAnAllocationThatIsTouched) {
  const int64_t before = PeakResidentBytes();
  EXPECT_GT(before, 0);
  const size_t n = 64 << 20;  // 64 MB, beyond anything the test had
  std::vector<char> block(n, 1);
  const int64_t current = CurrentResidentBytes();
  EXPECT_GE(current, int64_t(n));
  const int64_t after = PeakResidentBytes();
  EXPECT_GE(after, before);
  EXPECT_GE(after, int64_t(n));
  EXPECT_EQ(block[n / 2], 1);
}

TEST(Memory, FormatsDecimalUnits) {
  EXPECT_EQ(FormatBytes(512), "512 B");
  EXPECT_EQ(FormatBytes(1500), "1.5 kB");
  EXPECT_EQ(FormatBytes(31.2e6), "31.2 MB");
  EXPECT_EQ(FormatBytes(2.5e9), "2.5 GB");
}

}  // namespace
}  // namespace handtrack
