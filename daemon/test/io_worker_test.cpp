// The io worker against a producer thread playing the loop: every sample, status and event the
// "loop" queues is drained (CSV rows, the event log, the last status), while the main thread reads
// last_status()/events() concurrently. Run under ThreadSanitizer by tools/tsan.sh.
#include "spray/daemon/io_worker.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <ctime>

namespace spray::daemon {
namespace {

TEST(IoWorker, DrainsEverythingALoopThreadQueuesWhileOthersRead) {
  const auto csv = std::filesystem::temp_directory_path() /
                   ("spray-io-worker-" + std::to_string(::getpid()) + ".csv");
  LoopChannels ch(1024);
  IoWorkerConfig cfg{};
  cfg.telemetry_csv = csv.string();
  cfg.stack_bytes = 128 * 1024;
  constexpr int kSamples = 3000, kEvents = 50;
  {
    IoWorker worker(ch, cfg, nullptr, nullptr, nullptr);
    worker.start();
    std::atomic<bool> produced{false};
    std::thread loop([&] {  // the single producer, as the loop thread is
      for (int i = 0; i < kSamples; ++i) {
        TelemetrySample t{};
        t.t_ns = int64_t{i} * 1'000'000;
        t.p_filt_bar = 1.0 + i * 1e-3;
        while (!ch.telemetry.try_enqueue(t)) std::this_thread::yield();
        if (i % 100 == 0) {
          StatusSnapshot s{};
          s.t_ns = t.t_ns;
          s.cycles = static_cast<uint64_t>(i);
          while (!ch.status.try_enqueue(s)) std::this_thread::yield();
        }
        if (i % (kSamples / kEvents) == 0) {
          SupervisorEvent e{};
          e.t_ns = t.t_ns;
          e.kind = SupervisorEvent::Kind::FaultRaised;
          e.fault = FaultId::PressureStale;
          while (!ch.events.try_enqueue(e)) std::this_thread::yield();
        }
        ch.loop_alive.fetch_add(1, std::memory_order_relaxed);
      }
      produced = true;
    });
    // A reader beside the io thread, as the main thread and the report are.
    uint64_t seen_cycles = 0;
    while (!produced.load()) {
      if (const auto s = worker.last_status()) seen_cycles = std::max(seen_cycles, s->cycles);
      (void)worker.events().size();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    loop.join();
    worker.stop();  // drains what is left, then joins
    EXPECT_EQ(worker.telemetry_rows(), static_cast<uint64_t>(kSamples));
    EXPECT_EQ(worker.events().size(), static_cast<std::size_t>(kEvents));
    ASSERT_TRUE(worker.last_status().has_value());
    EXPECT_EQ(worker.last_status()->cycles, static_cast<uint64_t>(kSamples - 100));
    EXPECT_LE(seen_cycles, worker.last_status()->cycles);
  }
  std::ifstream in(csv);
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, kSamples + 1);  // header + one row per sample
  std::filesystem::remove(csv);
}

// Real time: the worker wakes about once per telemetry period, not every 2 ms, and still drains
// every sample. The bound is the pacer's own (at most 1 + retries wake-ups per period, however the
// producer is scheduled), over the time the test actually took.
TEST(IoWorker, PacedDrainWakesPerPeriodNotPerPollAndDrainsEverything) {
  LoopChannels ch(1024);
  IoWorkerConfig cfg{};
  cfg.stack_bytes = 128 * 1024;
  cfg.drain_period_s = 0.02;
  constexpr int kSamples = 15;
  const auto mono_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  IoWorker worker(ch, cfg, nullptr, nullptr, nullptr);
  const int64_t t0 = mono_ns();
  worker.start();
  for (int i = 1; i <= kSamples; ++i) {
    const timespec due{static_cast<time_t>((t0 + i * 20'000'000LL) / 1'000'000'000),
                       static_cast<long>((t0 + i * 20'000'000LL) % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, nullptr);
    TelemetrySample t{};
    t.t_ns = mono_ns();
    ASSERT_TRUE(ch.telemetry.try_enqueue(t));
  }
  // The thread itself drains the last one (stop() would drain what is left: not waited for).
  for (int i = 0; i < 2000 && ch.telemetry.size_approx() > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(ch.telemetry.size_approx(), 0u);
  const uint64_t wakeups = worker.wakeups();
  const double periods = static_cast<double>(mono_ns() - t0) / 20e6;
  worker.stop();
  EXPECT_GE(wakeups, static_cast<uint64_t>(kSamples) / 2);
  EXPECT_LE(static_cast<double>(wakeups), 4.0 * (periods + 1.0));  // a 2 ms poll: 10 per period
}

}  // namespace
}  // namespace spray::daemon
