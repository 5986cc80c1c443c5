#pragma once
// spray-dashboard's two halves and what they share: the DDS thread (DdsClient: takes Telemetry
// and Status, writes Commands) and the HTTP server's worker threads (cpp-httplib). They meet
// only in the Hub, under one mutex; DdsClient is used by the DDS thread alone.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "spray/dashboard/access.hpp"
#include "spray/dashboard/fault_history.hpp"
#include "spray/dashboard/status_document.hpp"
#include "spray/daemon/telemetry_types.hpp"
#include "spray/dds/dds_client.hpp"

namespace spray::dashboard {

using SteadyClock = std::chrono::steady_clock;

struct ServerOptions {
  ListenAddress listen{"127.0.0.1", 8080};
  std::string web_root;
  daemon::DdsClient::Options dds;
  double stream_hz = 50;
  double stale_after_s = 1.0;
  unsigned sections = 4;
  bool commands_enabled = false;
  std::string token;                 // required when commands_enabled
  double command_timeout_s = 3.0;
  unsigned max_streams = 4;          // concurrent /api/telemetry clients
  // Field job map: spray-task's TaskState (/api/task) and the job's maps as GeoJSON (/api/field).
  std::string field_geojson;         // the job's boundary and zones (--job), empty = none
};

class Hub {
 public:
  explicit Hub(const ServerOptions& o)
      : options_(o), ring_(static_cast<std::size_t>(o.stream_hz * kHistoryS) + 1) {}
  static constexpr double kHistoryS = 35.0;  // the charts' 30 s, replayed to a new page

  // DDS thread.
  void push_frame(std::string json, SteadyClock::time_point arrival);
  void push_status(const spray_rig_Status& s);
  std::vector<daemon::OperatorCommand> take_commands();

  // HTTP threads.
  struct Cursor {
    uint64_t frame = 0, status = 0;
    SteadyClock::time_point last_ping{};
    bool started = false;
  };
  // Waits up to `timeout` for frames or a Status newer than the cursor; appends the SSE text
  // (history on the first call, then telemetry / status / ping events) to out. False once the
  // hub is stopping.
  bool next_events(Cursor& c, std::string& out, std::chrono::milliseconds timeout);
  // The /api/status document; nullopt before the first Status (then dashboard_only is filled).
  std::optional<std::string> status_json(std::string& dashboard_only);
  // Sends a command through the DDS thread and waits for the daemon's answer in Status.
  // `sequence` is set to the number given to the command, answered or not.
  std::optional<daemon::CommandResult> command(daemon::OperatorCommand c,
                                               std::chrono::milliseconds timeout,
                                               uint32_t& sequence);
  bool acquire_stream();
  void release_stream();

  void stop();
  bool stopping() const;

  // Field job map: the newest TaskState (DDS thread) and its /api/task document (HTTP threads).
  void push_task(const spray_rig_TaskState& s);
  std::optional<std::string> task_json() const;

 private:
  DashboardInfo info_locked(SteadyClock::time_point now) const;
  std::string status_event_locked(SteadyClock::time_point now) const;

  const ServerOptions options_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  bool stop_ = false;
  const std::size_t ring_;
  std::deque<std::pair<uint64_t, std::string>> frames_;  // newest last
  uint64_t frame_seq_ = 0;
  std::optional<SteadyClock::time_point> last_telemetry_;
  std::optional<spray_rig_Status> status_;
  uint64_t status_seq_ = 0;
  FaultHistory history_;
  std::deque<daemon::CommandResult> outcomes_;  // every last_command seen, newest last
  std::vector<daemon::OperatorCommand> pending_;
  unsigned streams_ = 0;
  // Field job map.
  std::optional<spray_rig_TaskState> task_;
  SteadyClock::time_point task_at_{};
};

// Runs the DDS side until hub.stop(); the client (created by the caller, so start-up errors are
// reported before serving) is used by this thread alone from then on.
void run_dds_thread(Hub& hub, daemon::DdsClient& client, const ServerOptions& o);

// Serves until stop(); false when the address cannot be bound (message in `error`).
class HttpServer {
 public:
  HttpServer(Hub& hub, const ServerOptions& o);
  ~HttpServer();
  bool bind(std::string& error);
  void serve();  // blocks
  void stop();

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace spray::dashboard
