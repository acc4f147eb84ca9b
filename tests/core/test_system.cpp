// Machine facts (/proc) and byte formatting; progress and phase timer helpers.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "voxmesh/core/progress.h"
#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"

namespace voxmesh {
namespace {

TEST(FormatBytes, PicksTheLargestUnitBelow1024) {
  EXPECT_EQ(format_bytes(0), "0.00 B");
  EXPECT_EQ(format_bytes(1), "1.00 B");
  EXPECT_EQ(format_bytes(1023), "1023.00 B");
  EXPECT_EQ(format_bytes(1024), "1.00 KiB");
  EXPECT_EQ(format_bytes(1536), "1.50 KiB");
  EXPECT_EQ(format_bytes(1024.0 * 1024), "1.00 MiB");
  EXPECT_EQ(format_bytes(474.0 * 1024 * 1024), "474.00 MiB");
  EXPECT_EQ(format_bytes(3.5 * 1024 * 1024 * 1024), "3.50 GiB");
  EXPECT_EQ(format_bytes(2.0 * 1024 * 1024 * 1024 * 1024), "2.00 TiB");
}

TEST(FormatBytes, StaysInTiBBeyondIt) {
  // No unit above TiB: the number grows instead of indexing past the unit table.
  EXPECT_EQ(format_bytes(1024.0 * 1024 * 1024 * 1024 * 1024), "1024.00 TiB");
  // A huge count still fits the formatting buffer and keeps its unit.
  const std::string huge = format_bytes(1e30);
  EXPECT_EQ(huge.substr(huge.size() - 4), " TiB") << huge;
  EXPECT_EQ(huge.substr(0, 6), "909494") << huge;  // 1e30 / 2^40 = 9.09494e17
}

TEST(FormatBytes, UnknownMemoryStaysReadable) {
  // peak_memory_bytes() returns -1 when unknown; it is printed as is.
  EXPECT_EQ(format_bytes(-1), "-1.00 B");
}

TEST(SystemMemory, AvailableMemoryIsKnownOnLinux) {
  const std::int64_t avail = available_memory_bytes();
  ASSERT_GT(avail, 0);
  EXPECT_EQ(avail % 1024, 0);  // /proc/meminfo counts kB
}

TEST(SystemMemory, PeakGrowsWithTouchedMemory) {
  const std::int64_t before = peak_memory_bytes();
  ASSERT_GT(before, 0);
  EXPECT_EQ(before % 1024, 0);
  // Touch 64 MiB more than the current peak so the high-water mark must rise past it.
  const std::size_t bytes = static_cast<std::size_t>(before) + (std::size_t{64} << 20);
  auto block = std::make_unique<char[]>(bytes);
  std::memset(block.get(), 1, bytes);
  const std::int64_t after = peak_memory_bytes();
  EXPECT_GE(after, static_cast<std::int64_t>(bytes)) << block[bytes / 2];
  EXPECT_GT(after, before);
}

TEST(PhaseTimer, LapsInOrderAndNonNegative) {
  PhaseTimer t;
  EXPECT_TRUE(t.phases().empty());
  t.lap("read");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  t.lap("mesh");
  t.lap("write");
  ASSERT_EQ(t.phases().size(), 3u);
  EXPECT_EQ(t.phases()[0].first, "read");
  EXPECT_EQ(t.phases()[1].first, "mesh");
  EXPECT_EQ(t.phases()[2].first, "write");
  for (const auto& [name, s] : t.phases()) EXPECT_GE(s, 0.0) << name;
  // steady_clock and sleep_for guarantee at least the slept time in the phase that slept.
  EXPECT_GE(t.phases()[1].second, 0.020);
}

TEST(PhaseTimer, PhasesPartitionTheElapsedTime) {
  const auto start = std::chrono::steady_clock::now();
  PhaseTimer t;
  for (int i = 0; i < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    t.lap("p" + std::to_string(i));
  }
  const double outside =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double sum = 0;
  for (const auto& phase : t.phases()) sum += phase.second;
  // Consecutive laps share their boundaries: nothing counted twice, nothing lost.
  EXPECT_LE(sum, outside);
  EXPECT_GE(sum, 0.010);
}

TEST(Progress, EmptyCallbackIsANoOpAndASetOneIsCalled) {
  report_progress({}, "mesh", 0.5);  // must not throw or crash
  std::vector<std::pair<std::string, double>> calls;
  ProgressCallback cb = [&](const std::string& phase, double f) { calls.emplace_back(phase, f); };
  report_progress(cb, "mesh", 0.25);
  report_progress(cb, "write", 1.0);
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_EQ(calls[0].first, "mesh");
  EXPECT_DOUBLE_EQ(calls[0].second, 0.25);
  EXPECT_EQ(calls[1].first, "write");
  EXPECT_DOUBLE_EQ(calls[1].second, 1.0);
}

}  // namespace
}  // namespace voxmesh
