#include "dashboard_server.hpp"

#include <fmt/format.h>
#include <httplib.h>
#include <sys/socket.h>

#include <algorithm>
#include <memory>
#include <random>

#include "spray/dashboard/command_request.hpp"
#include "spray/dashboard/telemetry_stream.hpp"
#include "spray/dds/sample_conversion.hpp"
#include "spray/dashboard/task_document.hpp"  // field job map
#include "spray/dashboard/task_state_reader.hpp"

namespace spray::dashboard {
namespace {

using namespace std::chrono_literals;
constexpr std::size_t kOutcomeRing = 32;

double seconds(SteadyClock::duration d) { return std::chrono::duration<double>(d).count(); }

const char* kind_name(daemon::OperatorCommand::Kind k) {
  using K = daemon::OperatorCommand::Kind;
  switch (k) {
    case K::TargetRate: return "target_rate";
    case K::SprayOnOff: return "spray";
    case K::SelectController: return "controller";
    case K::ManualPressure: return "manual_pressure";
    case K::AutoRate: return "auto_rate";
    case K::Sections: return "sections";
    case K::SectionsAt: return "sections_at";      // field job
    case K::TargetRateAt: return "target_rate_at";
  }
  return "?";
}

}  // namespace

// --- Hub ------------------------------------------------------------------------------------

void Hub::push_frame(std::string json, SteadyClock::time_point arrival) {
  {
    std::lock_guard lock(m_);
    frames_.emplace_back(++frame_seq_, std::move(json));
    while (frames_.size() > ring_) frames_.pop_front();
    last_telemetry_ = arrival;
  }
  cv_.notify_all();
}

void Hub::push_status(const spray_rig_Status& s) {
  {
    std::lock_guard lock(m_);
    history_.on_status(s, std::chrono::duration<double>(
                              std::chrono::system_clock::now().time_since_epoch()).count());
    status_ = s;
    ++status_seq_;
    const auto& lc = s.last_command;
    if (lc.sequence_no != 0 && (outcomes_.empty() || outcomes_.back().sequence != lc.sequence_no)) {
      daemon::CommandResult r;
      r.sequence = lc.sequence_no;
      r.accepted = lc.accepted;
      for (std::size_t i = 0; i + 1 < r.reason.size() && i < sizeof lc.reason && lc.reason[i]; ++i)
        r.reason[i] = lc.reason[i];
      outcomes_.push_back(r);
      while (outcomes_.size() > kOutcomeRing) outcomes_.pop_front();
    }
  }
  cv_.notify_all();
}

std::vector<daemon::OperatorCommand> Hub::take_commands() {
  std::lock_guard lock(m_);
  std::vector<daemon::OperatorCommand> out;
  out.swap(pending_);
  return out;
}

DashboardInfo Hub::info_locked(SteadyClock::time_point now) const {
  DashboardInfo i;
  i.telemetry_age_s = last_telemetry_ ? seconds(now - *last_telemetry_) : -1.0;
  i.stale_after_s = options_.stale_after_s;
  i.commands_enabled = options_.commands_enabled;
  i.sections = options_.sections;
  i.stream_hz = options_.stream_hz;
  return i;
}

std::string Hub::status_event_locked(SteadyClock::time_point now) const {
  return "event: status\ndata: " + status_document(*status_, history_, info_locked(now)).dump() +
         "\n\n";
}

bool Hub::next_events(Cursor& c, std::string& out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(m_);
  if (!c.started) {
    c.started = true;
    out += "retry: 1000\n\n";  // EventSource reconnects after 1 s when the stream breaks
    for (const auto& f : frames_) {
      out += "event: history\ndata: ";
      out += f.second;
      out += "\n\n";
    }
    c.frame = frame_seq_;
    c.status = status_seq_;
    if (status_) out += status_event_locked(SteadyClock::now());
    c.last_ping = SteadyClock::now() - 1h;
  } else {
    cv_.wait_for(lock, timeout, [&] {
      return stop_ || frame_seq_ > c.frame || status_seq_ > c.status;
    });
  }
  if (stop_) return false;
  const auto now = SteadyClock::now();
  for (const auto& [seq, json] : frames_) {
    if (seq <= c.frame) continue;
    out += "event: telemetry\ndata: ";
    out += json;
    out += "\n\n";
  }
  c.frame = frame_seq_;
  if (status_seq_ > c.status && status_) {
    out += status_event_locked(now);
    c.status = status_seq_;
  }
  if (now - c.last_ping >= 1s) {  // also how a vanished client is noticed within a second
    c.last_ping = now;
    const DashboardInfo i = info_locked(now);
    if (i.telemetry_age_s >= 0)
      out += fmt::format("event: ping\ndata: {{\"telemetry_age_s\":{:.3f}}}\n\n", i.telemetry_age_s);
    else
      out += "event: ping\ndata: {\"telemetry_age_s\":null}\n\n";
  }
  return true;
}

std::optional<std::string> Hub::status_json(std::string& dashboard_only) {
  std::lock_guard lock(m_);
  const auto now = SteadyClock::now();
  if (!status_) {
    dashboard_only = dashboard_part(history_, info_locked(now)).dump();
    return std::nullopt;
  }
  return status_document(*status_, history_, info_locked(now)).dump(2);
}

std::optional<daemon::CommandResult> Hub::command(daemon::OperatorCommand c,
                                                  std::chrono::milliseconds timeout,
                                                  uint32_t& sequence) {
  thread_local std::mt19937 rng{std::random_device{}()};
  std::unique_lock lock(m_);
  do c.sequence = static_cast<uint32_t>(rng()); while (c.sequence == 0);  // 0: "none yet"
  const uint32_t seq = c.sequence;
  pending_.push_back(c);
  std::optional<daemon::CommandResult> found;
  cv_.wait_for(lock, timeout, [&] {
    for (const auto& r : outcomes_)
      if (r.sequence == seq) found = r;
    return stop_ || found.has_value();
  });
  sequence = seq;  // without an answer, still tells the caller which Status answer to look for
  return found;
}

bool Hub::acquire_stream() {
  std::lock_guard lock(m_);
  if (streams_ >= options_.max_streams) return false;
  ++streams_;
  return true;
}

void Hub::release_stream() {
  std::lock_guard lock(m_);
  if (streams_ > 0) --streams_;
}

void Hub::stop() {
  {
    std::lock_guard lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
}

bool Hub::stopping() const {
  std::lock_guard lock(m_);
  return stop_;
}

// Field job map.
void Hub::push_task(const spray_rig_TaskState& s) {
  std::lock_guard lock(m_);
  task_ = s;
  task_at_ = SteadyClock::now();
}

std::optional<std::string> Hub::task_json() const {
  std::lock_guard lock(m_);
  if (!task_) return std::nullopt;
  const double age = std::chrono::duration<double>(SteadyClock::now() - task_at_).count();
  return task_state_json(*task_, age).dump();
}

// --- DDS thread -------------------------------------------------------------------------------

void run_dds_thread(Hub& hub, daemon::DdsClient& client, const ServerOptions& o) {
  StreamDecimator decimator(o.stream_hz);
  DoseTracker dose;
  std::vector<spray_rig_Telemetry> batch;
  batch.reserve(256);
  uint64_t last_cycles = 0;
  // Field job map: spray-task's state, when one runs (a reader that fails only costs the map).
  std::unique_ptr<TaskStateReader> task_reader;
  try {
    task_reader = std::make_unique<TaskStateReader>(o.dds.domain_id, o.dds.network_interface, o.dds.rig_id);
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-dashboard: no field map: {}\n", e.what());
  }
  spray_rig_TaskState task{};
  while (!hub.stopping()) {
    if (task_reader && task_reader->take(task)) hub.push_task(task);
    client.wait_for_data(20ms);  // also bounds how long a command waits to be written
    client.take_telemetry(batch);
    const auto now = SteadyClock::now();
    for (const auto& t : batch) {
      dose.add(t);
      if (decimator.pass(t.t_ns)) hub.push_frame(telemetry_frame_json(t, dose), now);
    }
    if (auto s = client.take_status()) {
      if (s->cycles < last_cycles) dose.reset();  // another daemon run: its dose starts at 0
      last_cycles = s->cycles;
      hub.push_status(*s);
    }
    for (const auto& c : hub.take_commands()) {
      spray_rig_Command sample{};
      daemon::to_dds(c, o.dds.rig_id, sample);
      if (!client.send_command(sample))
        fmt::print(stderr, "spray-dashboard: command {} could not be written to DDS\n", c.sequence);
    }
  }
}

// --- HTTP -------------------------------------------------------------------------------------

struct HttpServer::Impl {
  Hub& hub;
  const ServerOptions& o;
  httplib::Server svr;

  Impl(Hub& h, const ServerOptions& opts) : hub(h), o(opts) {}

  static void json(httplib::Response& res, int status, const nlohmann::ordered_json& body) {
    res.status = status;
    res.set_header("Cache-Control", "no-store");
    res.set_content(body.dump(), "application/json");
  }

  void routes() {
    const unsigned workers = o.max_streams + 4;  // streams hold a worker each; keep some free
    svr.new_task_queue = [workers] { return new httplib::ThreadPool(workers); };
    // cpp-httplib's default also sets SO_REUSEPORT, which lets a second dashboard (or anything
    // else) bind the same port and take half the requests: SO_REUSEADDR only.
    svr.set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    svr.set_keep_alive_timeout(2);
    svr.set_read_timeout(5, 0);
    svr.set_write_timeout(5, 0);
    svr.set_payload_max_length(4096);
    svr.set_default_headers({
        {"X-Content-Type-Options", "nosniff"},
        {"Referrer-Policy", "no-referrer"},
        {"X-Frame-Options", "DENY"},
        // Everything from this server; nothing from anywhere else, ever.
        {"Content-Security-Policy",
         "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
         "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"},
    });

    svr.Get("/api/status", [this](const httplib::Request&, httplib::Response& res) {
      std::string dash;
      if (auto s = hub.status_json(dash)) {
        res.set_header("Cache-Control", "no-store");
        res.set_content(*s, "application/json");
        return;
      }
      nlohmann::ordered_json body;
      body["error"] = "no Status from spray-rigd yet (is it running, with dds.enabled, on this "
                      "DDS domain and interface?)";
      body["dashboard"] = nlohmann::ordered_json::parse(dash);
      json(res, 503, body);
    });

    // Field job map: spray-task's state and the job's maps (404 until there is one).
    svr.Get("/api/task", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      if (auto t = hub.task_json()) {
        res.set_content(*t, "application/json");
      } else {
        json(res, 404, {{"error", "no spray-task state yet (is spray-task running on this DDS domain?)"}});
      }
    });
    svr.Get("/api/field", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      if (o.field_geojson.empty()) {
        json(res, 404, {{"error", "no job map (start spray-dashboard with --job FILE)"}});
        return;
      }
      res.set_content(o.field_geojson, "application/geo+json");
    });
    svr.Get("/api/telemetry", [this](const httplib::Request&, httplib::Response& res) {
      if (!hub.acquire_stream()) {
        json(res, 503, {{"error", fmt::format("too many telemetry streams (at most {})", o.max_streams)}});
        return;
      }
      res.set_header("Cache-Control", "no-store");
      res.set_header("X-Accel-Buffering", "no");
      auto cursor = std::make_shared<Hub::Cursor>();
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, cursor](std::size_t, httplib::DataSink& sink) {
            std::string out;
            if (!hub.next_events(*cursor, out, std::chrono::milliseconds(250))) {
              sink.done();
              return true;
            }
            if (!out.empty() && !sink.write(out.data(), out.size())) return false;
            return true;
          },
          [this](bool) { hub.release_stream(); });
    });

    svr.Post("/api/command", [this](const httplib::Request& req, httplib::Response& res) {
      if (!o.commands_enabled) {
        json(res, 403, {{"error", "commands are disabled on this dashboard (start it with "
                                  "--commands-enabled --token-file FILE)"}});
        return;
      }
      if (!bearer_matches(req.get_header_value("Authorization"), o.token)) {
        res.set_header("WWW-Authenticate", "Bearer realm=\"spray-dashboard\"");
        json(res, 401, {{"error", "missing or wrong bearer token"}});
        fmt::print(stderr, "spray-dashboard: command from {} refused: no valid token\n",
                   req.remote_addr);
        return;
      }
      daemon::OperatorCommand c;
      try {
        c = parse_command_request(req.body);
      } catch (const std::invalid_argument& e) {
        json(res, 400, {{"error", e.what()}});
        return;
      }
      const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.command_timeout_s * 1000));
      uint32_t seq = 0;
      const auto r = hub.command(c, timeout, seq);
      if (!r) {
        json(res, 504, {{"sequence", seq}, {"error", fmt::format("no answer from spray-rigd within {} s (is it "
                                              "running with dds.commands_enabled = true?)",
                                              o.command_timeout_s)}});
        fmt::print(stderr, "spray-dashboard: command {} from {}: no answer\n", kind_name(c.kind),
                   req.remote_addr);
        return;
      }
      const std::string reason(daemon::bounded_view(r->reason.data(), r->reason.size()));
      fmt::print(stderr, "spray-dashboard: command {} from {}: {} ({})\n", kind_name(c.kind),
                 req.remote_addr, r->accepted ? "accepted" : "rejected", reason);
      json(res, r->accepted ? 200 : 422,
           {{"sequence", r->sequence}, {"accepted", r->accepted}, {"reason", reason}});
    });
  }
};

HttpServer::HttpServer(Hub& hub, const ServerOptions& o) : impl_(new Impl(hub, o)) {}
HttpServer::~HttpServer() { delete impl_; }

bool HttpServer::bind(std::string& error) {
  impl_->routes();
  if (!impl_->svr.set_mount_point("/", impl_->o.web_root)) {
    error = fmt::format("--web-root {}: not a directory", impl_->o.web_root);
    return false;
  }
  if (!impl_->svr.bind_to_port(impl_->o.listen.host, impl_->o.listen.port)) {
    error = fmt::format("--listen {}:{}: cannot bind (address in use, or not on this machine?)",
                        impl_->o.listen.host, impl_->o.listen.port);
    return false;
  }
  return true;
}

void HttpServer::serve() { impl_->svr.listen_after_bind(); }
void HttpServer::stop() { impl_->svr.stop(); }

}  // namespace spray::dashboard
