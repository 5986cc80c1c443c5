#include "spray/daemon/process_stats.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <thread>

using namespace spray::daemon;

TEST(ProcessStats, CpuPercentIsCpuTimeOverWallTime) {
  CpuSample a{1'000'000'000, 100, 0};
  CpuSample b{2'000'000'000, 250'000'100, 250'000'000};
  EXPECT_DOUBLE_EQ(cpu_percent(a, b), 50.0);
  EXPECT_DOUBLE_EQ(cpu_percent(a, a), 0.0);  // no wall time: 0, not NaN
  EXPECT_DOUBLE_EQ(cpu_percent(b, a), 0.0);
}

TEST(ProcessStats, BusyWorkShowsUpAsCpuTime) {
  const CpuSample start = sample_thread_cpu();
  // Spin until the kernel has accounted >= 20 ms of CPU to this thread (bounded).
  volatile double x = 1.0;
  CpuSample now = start;
  for (int round = 0; round < 100'000 && now.cpu_ns() - start.cpu_ns() < 20'000'000; ++round) {
    for (int i = 0; i < 100'000; ++i) x = x * 1.0000001 + 1e-9;
    now = sample_thread_cpu();
  }
  EXPECT_GE(now.cpu_ns() - start.cpu_ns(), 20'000'000);
  EXPECT_GT(cpu_percent(start, now), 0.0);
  EXPECT_GE(sample_process_cpu().cpu_ns(), now.cpu_ns());  // process includes this thread
}

TEST(ProcessStats, SleepingThreadUsesLittleCpu) {
  const CpuSample start = sample_thread_cpu();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const CpuSample end = sample_thread_cpu();
  EXPECT_GE(end.wall_ns - start.wall_ns, 200'000'000);
  EXPECT_LT(cpu_percent(start, end), 50.0);
}

TEST(ProcessStats, RssGrowsWhenMemoryIsTouched) {
  const int64_t before_max = max_rss_kib();
  const int64_t before_now = current_rss_kib();
  ASSERT_GT(before_max, 0);
  ASSERT_GT(before_now, 0);
  constexpr std::size_t kBytes = 64u << 20;
  auto block = std::make_unique<char[]>(kBytes);
  std::memset(block.get(), 1, kBytes);
  asm volatile("" : : "g"(block.get()) : "memory");
  EXPECT_GE(current_rss_kib(), before_now + 60 * 1024);
  EXPECT_GE(max_rss_kib(), current_rss_kib() - 1024);
}

TEST(ProcessStats, MeterReportsSinceConstruction) {
  ProcessCpuMeter meter;
  EXPECT_GE(meter.percent(), 0.0);
  meter.restart();
  EXPECT_GE(meter.percent(), 0.0);
}
