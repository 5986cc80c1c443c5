// spray-dashboard: the rig in a browser. Subscribes to spray-rigd's Telemetry and Status over DDS,
// serves one page, the current Status as JSON and a decimated Server-Sent Events stream, and
// (only when enabled, with a bearer token) passes operator commands to the daemon over DDS,
// where the daemon range-checks them. Not real-time: normal scheduling, no locked memory.
// Exit codes: 0 stopped by SIGINT/SIGTERM, 1 start-up failure, 2 bad command line.
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

// g++ 12 -O2 reports a false null dereference inside CLI11's own string splitting.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "dashboard_server.hpp"
#include "field_document.hpp"
#include "spray/dashboard/access.hpp"

namespace {

namespace fs = std::filesystem;
using namespace spray::dashboard;

// The page beside the binary in a build tree (tools/spray_dashboard/web), else the installed one
// relative to the binary (<prefix>/bin -> <prefix>/share/spray-rig/dashboard), else the
// configure-time prefix's.
std::string default_web_root() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && fs::exists(exe.parent_path() / "web" / "index.html", ec))
    return (exe.parent_path() / "web").string();
  if (!ec) {
    const fs::path installed = (exe.parent_path() / SPRAY_DASHBOARD_WEB_RELATIVE).lexically_normal();
    if (fs::exists(installed / "index.html", ec)) return installed.string();
  }
  return SPRAY_DASHBOARD_WEB_DIR;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spray-dashboard: spray-rigd's live page (DDS Telemetry/Status in, Commands out)"};
  ServerOptions o;
  std::string listen = "127.0.0.1:8080";
  std::string token_file;
  app.add_option("--listen", listen,
                 "ADDR:PORT to serve on; numeric address ([::1]:8080 for IPv6). Anything but "
                 "loopback exposes the page to that network")
      ->capture_default_str();
  app.add_option("--web-root", o.web_root, "directory with index.html (default: the installed page)");
  app.add_option("--domain", o.dds.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--interface", o.dds.network_interface,
                 "network interface for DDS (default: CYCLONEDDS_URI / Cyclone's default)");
  app.add_option("--rig", o.dds.rig_id, "rig id to show and command (default: any rig)");
  app.add_option("--stream-hz", o.stream_hz, "telemetry stream rate to the browser, Hz")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--stale-after", o.stale_after_s, "seconds without telemetry before 'stale'")
      ->check(CLI::Range(0.1, 60.0))
      ->capture_default_str();
  app.add_option("--sections", o.sections, "boom sections shown as toggles")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
  app.add_flag("--commands-enabled", o.commands_enabled,
               "accept POST /api/command (needs --token-file; the daemon needs "
               "dds.commands_enabled = true)");
  app.add_option("--token-file", token_file,
                 "file whose first line is the bearer token; must not be readable by group/other");
  app.add_option("--command-timeout", o.command_timeout_s,
                 "seconds to wait for the daemon's answer to a command")
      ->check(CLI::Range(0.1, 30.0))
      ->capture_default_str();
  std::string job_path;  // field job map
  app.add_option("--job", job_path, "job file whose boundary and zones the field map draws");
  CLI11_PARSE(app, argc, argv);

  try {
    o.listen = parse_listen_address(listen);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "spray-dashboard: {}\n", e.what());
    return 2;
  }
  if (o.commands_enabled && token_file.empty()) {
    fmt::print(stderr, "spray-dashboard: --commands-enabled needs --token-file FILE\n");
    return 2;
  }
  if (!job_path.empty()) {  // field job map
    try {
      o.field_geojson = field_geojson(job_path);
    } catch (const std::exception& e) {
      fmt::print(stderr, "spray-dashboard: --job: {}\n", e.what());
      return 1;
    }
  }
  if (o.web_root.empty()) o.web_root = default_web_root();
  std::error_code ec;
  if (!fs::exists(fs::path(o.web_root) / "index.html", ec)) {
    fmt::print(stderr, "spray-dashboard: --web-root {}: no index.html there\n", o.web_root);
    return 1;
  }
  o.dds.telemetry = o.dds.status = true;
  o.dds.commands = o.commands_enabled;

  // Signals go to main's sigwait only: worker threads inherit the blocked mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::unique_ptr<spray::daemon::DdsClient> client;
  try {
    if (o.commands_enabled) o.token = load_token_file(token_file);
    client = std::make_unique<spray::daemon::DdsClient>(o.dds);
  } catch (const std::exception& e) {
    fmt::print(stderr, "spray-dashboard: {}\n", e.what());
    return 1;
  }
  Hub hub(o);
  HttpServer http(hub, o);
  std::string error;
  if (!http.bind(error)) {
    fmt::print(stderr, "spray-dashboard: {}\n", error);
    return 1;
  }
  if (!o.listen.loopback())
    fmt::print(stderr, "spray-dashboard: note: listening on {} (not loopback): the page is "
                       "reachable from that network\n", o.listen.host);

  std::string failure;
  std::thread dds([&] {
    try {
      run_dds_thread(hub, *client, o);
    } catch (const std::exception& e) {
      failure = e.what();
      kill(getpid(), SIGTERM);
    }
  });
  std::thread web([&] { http.serve(); });
  const std::string shown = o.listen.host.find(':') != std::string::npos
                                ? "[" + o.listen.host + "]" : o.listen.host;
  fmt::print("spray-dashboard: serving http://{}:{}/ (commands {}, stream {:g} Hz, DDS domain {})\n",
             shown, o.listen.port, o.commands_enabled ? "enabled" : "disabled", o.stream_hz,
             o.dds.domain_id);
  std::fflush(stdout);

  int sig = 0;
  sigwait(&signals, &sig);
  hub.stop();
  http.stop();
  web.join();
  dds.join();
  if (!failure.empty()) {
    fmt::print(stderr, "spray-dashboard: DDS: {}\n", failure);
    return 1;
  }
  return 0;
}
