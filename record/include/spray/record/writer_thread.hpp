#pragma once
// The record's writer thread, as spray-rigd's field job and spray-task run it: the SQLite commits
// (synchronous = FULL) run here, never on the loop's or the fixes' thread. It calls drain() until
// stopped, sleeping 2 ms whenever drain() found nothing, and once more after the stop so that
// nothing already queued is lost. drain()'s first exception ends it; join() returns its text.
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <utility>

namespace spray::record {

class WriterThread {
 public:
  using Drain = std::function<bool()>;  // true: it took something from its queues
  explicit WriterThread(Drain drain) : drain_(std::move(drain)), thread_([this] { run(); }) {}
  WriterThread(const WriterThread&) = delete;
  WriterThread& operator=(const WriterThread&) = delete;
  ~WriterThread() { join(); }  // an early exit still stops the writer

  // Stops it after one last drain; "" or what drain() threw. Idempotent.
  std::string join() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return error_;
  }

 private:
  void run() noexcept {
    try {
      for (;;) {
        const bool last = stop_.load();
        const bool any = drain_();
        if (last) break;
        if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    } catch (const std::exception& e) {
      error_ = e.what();
    } catch (...) {
      error_ = "unknown error";
    }
  }
  Drain drain_;
  std::atomic<bool> stop_{false};
  std::string error_;
  std::thread thread_;  // last: started once the members it uses are
};

}  // namespace spray::record
