// Publishing after start-up must not touch the heap (registered instances, fixed-size samples).
// Counts malloc/calloc/realloc by interposing them, Cyclone's included, on the thread that calls
// the bridge only: Cyclone's own receive and housekeeping threads allocate when they please
// (discovery, lease renewal), and counting them made this test fail at random under load.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "dds_test_domain.hpp"
#include "spray/dds/dds_bridge.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}

namespace {
// thread_local in the executable: static TLS, so reading it inside malloc does not allocate.
thread_local bool g_counting = false;
std::atomic<unsigned long> g_allocations{0};
void count() {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// The interposers: glibc's free() handles what these return.
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  count();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}

namespace spray::daemon {
namespace {

TEST(DdsBridgeAllocations, CounterSeesAnAllocation) {  // the test can fail
  g_allocations = 0;
  g_counting = true;
  void* volatile p = malloc(16);
  g_counting = false;
  free(p);
  EXPECT_EQ(g_allocations.load(), 1u);
}

// What the bridge itself adds: thinning, conversion, an empty command take. Cyclone 0.10.2's own
// dds_write still allocates (serdata + serialised buffer + key: 4 per write for these keyed
// topics even with registered instances), so that part is reported, not asserted; the io
// thread that publishes is not real-time.
TEST(DdsBridgeAllocations, BridgeWorkAroundDdsWriteDoesNotAllocate) {
  DdsSettings s;
  s.domain_id = test::use_loopback_and_private_domain();
  s.rig_id = "rig-alloc";
  s.commands_enabled = true;
  DdsBridge bridge(s);
  std::vector<OperatorCommand> commands;
  commands.reserve(16);
  TelemetrySample t;
  for (int i = 0; i < 10; ++i) {
    t.t_ns = int64_t{i} * 10'000'000;
    bridge.publish_telemetry(t);
    bridge.take_commands(commands);
  }
  // 1 kHz of samples for a 100 Hz topic: the published one of each period is not counted, the
  // thinned ones (and empty command takes) are.
  g_allocations = 0;
  for (int k = 100; k < 200; ++k) {
    t.t_ns = int64_t{k} * 10'000'000;
    bridge.publish_telemetry(t);
    g_counting = true;
    for (int ms = 1; ms <= 7; ++ms) {
      t.t_ns = int64_t{k} * 10'000'000 + ms * 1'000'000;
      bridge.publish_telemetry(t);
      bridge.take_commands(commands);
    }
    g_counting = false;
  }
  EXPECT_EQ(g_allocations.load(), 0u);
  EXPECT_EQ(bridge.counters().telemetry_thinned, 700u);
}

TEST(DdsBridgeAllocations, ReportsCycloneAllocationsPerWrite) {
  DdsSettings s;
  s.domain_id = test::use_loopback_and_private_domain();
  s.rig_id = "rig-alloc";
  DdsBridge bridge(s);
  TelemetrySample t;
  StatusSnapshot st;
  for (int i = 0; i < 10; ++i) {
    t.t_ns = int64_t{i} * 10'000'000;
    bridge.publish_telemetry(t);
    bridge.publish_status(st);
  }
  g_allocations = 0;
  g_counting = true;
  for (int i = 10; i < 110; ++i) {
    t.t_ns = int64_t{i} * 10'000'000;
    bridge.publish_telemetry(t);
  }
  g_counting = false;
  const double telemetry = static_cast<double>(g_allocations.exchange(0));
  g_counting = true;
  for (int i = 0; i < 100; ++i) bridge.publish_status(st);
  g_counting = false;
  const double status = static_cast<double>(g_allocations.exchange(0));
  RecordProperty("telemetry_allocations_per_write", std::to_string(telemetry / 100.0));
  RecordProperty("status_allocations_per_write", std::to_string(status / 100.0));
  std::printf("dds_write allocations per write: telemetry %.2f, status %.2f\n", telemetry / 100.0,
              status / 100.0);
  EXPECT_EQ(bridge.counters().telemetry_written, 110u);
  EXPECT_EQ(bridge.counters().status_written, 110u);
  EXPECT_EQ(bridge.counters().telemetry_failed + bridge.counters().status_failed, 0u);
}

}  // namespace
}  // namespace spray::daemon
