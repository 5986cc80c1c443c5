#pragma once
// The only ways data crosses between the real-time loop thread and the rest of the daemon:
// single-producer/single-consumer lock-free queues, allocated once at start-up.
// (readerwriterqueue: try_enqueue/try_dequeue never allocate once constructed with capacity.)
#include <readerwriterqueue/readerwriterqueue.h>

#include <atomic>
#include <cstdint>

#include "spray/daemon/supervisor.hpp"
#include "spray/daemon/telemetry_types.hpp"

namespace spray::daemon {

struct LoopChannels {
  explicit LoopChannels(std::size_t telemetry_capacity = 8192)
      : telemetry(telemetry_capacity), status(64), events(1024), commands(256), rejected(256),
        results(256) {}
  // loop → io thread
  moodycamel::ReaderWriterQueue<TelemetrySample> telemetry;
  moodycamel::ReaderWriterQueue<StatusSnapshot> status;
  moodycamel::ReaderWriterQueue<SupervisorEvent> events;
  // io thread → loop (already range-checked)
  moodycamel::ReaderWriterQueue<OperatorCommand> commands;
  // io thread → loop: commands the io thread refused, so the Status carries the reason
  moodycamel::ReaderWriterQueue<CommandResult> rejected;
  // loop → io thread: what the loop did with each command it was handed
  moodycamel::ReaderWriterQueue<CommandResult> results;
  // liveness for the watchdog: the loop increments it every cycle
  std::atomic<uint64_t> loop_alive{0};
  std::atomic<uint64_t> telemetry_dropped{0};
  std::atomic<bool> stop{false};
};

}  // namespace spray::daemon
