// Crash test: spray-record is SIGKILLed 20 times at random moments of a synthetic field job and
// restarted on the same job each time. Checks every file (PRAGMA integrity_check, ogrinfo), the loss
// per kill against the stated interval (one record interval + one sample), that nothing is recorded
// twice after a resume, and that the final file holds exactly the records of an uninterrupted run.
// Usage: spray_record_crash_test SPRAY_RECORD JOB_FILE
#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "spray/record/geopackage.hpp"
#include "spray/record/job_file.hpp"
#include "spray/record/job_record.hpp"

using namespace spray::record;
namespace fs = std::filesystem;

namespace {

constexpr int kKills = 20;
constexpr double kInterval = 1.0;
constexpr double kDt = 0.1;
const char* kSections = "24";
const char* kDuration = "900";

int failures = 0;
void check(bool ok, const std::string& what) {
  if (!ok) {
    ++failures;
    std::printf("FAIL: %s\n", what.c_str());
  }
}

struct Child {
  pid_t pid = -1;
  int out = -1;
};

Child spawn(const std::vector<std::string>& args) {
  int p[2];
  if (pipe(p) != 0) std::abort();
  Child c;
  c.pid = fork();
  if (c.pid == 0) {
    dup2(p[1], 1);
    close(p[0]);
    close(p[1]);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(p[1]);
  c.out = p[0];
  return c;
}

// Reads lines until the deadline (or EOF); keeps the last "t <time>" seen.
bool pump(int fd, std::string& buf, double& last_t, double& resume_t, std::chrono::steady_clock::time_point until) {
  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= until) return true;
    pollfd pfd{fd, POLLIN, 0};
    const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count()) + 1;
    if (poll(&pfd, 1, ms) <= 0) continue;
    char tmp[4096];
    const ssize_t n = read(fd, tmp, sizeof tmp);
    if (n <= 0) return false;  // EOF
    buf.append(tmp, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = buf.find('\n')) != std::string::npos) {
      const std::string line = buf.substr(0, nl);
      buf.erase(0, nl + 1);
      double v = 0.0;
      if (std::sscanf(line.c_str(), "t %lf", &v) == 1) last_t = v;
      if (std::sscanf(line.c_str(), "resume %lf", &v) == 1) resume_t = v;
    }
  }
}

std::string sqlite_check(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return "cannot open";
  sqlite3_stmt* st = nullptr;
  std::string r = "no answer";
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
    r = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  sqlite3_finalize(st);
  sqlite3_close(db);
  return r;
}

using Key = std::tuple<int, long>;  // section, t_start in ms
Key key(const AsAppliedRecord& r) { return {r.section, std::lround(r.t_start_s * 1000.0)}; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s SPRAY_RECORD JOB_FILE\n", argv[0]);
    return 2;
  }
  const std::string tool = argv[1], job_file = argv[2];
  const JobInfo job = load_job_file(job_file);
  const fs::path dir = fs::temp_directory_path() / fmt::format("spray_record_crash_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string ref = (dir / "reference.gpkg").string(), crash = (dir / "crash.gpkg").string();
  const bool have_ogrinfo = std::system("command -v ogrinfo >/dev/null 2>&1") == 0;

  // The uninterrupted run the killed one must end equal to.
  {
    const std::string cmd = fmt::format("{} run --job {} --gpkg {} --sections {} --duration {} --speedup 0 >/dev/null",
                                        tool, job_file, ref, kSections, kDuration);
    if (std::system(cmd.c_str()) != 0) {
      std::printf("FAIL: reference run: %s\n", cmd.c_str());
      return 1;
    }
  }
  std::map<Key, AsAppliedRecord> reference;
  double ref_area = 0.0, ref_volume = 0.0;
  {
    GpkgStore s(ref, Crs{});
    for (auto& r : s.read(job.id)) {
      ref_volume += r.volume_l;
      reference.emplace(key(r), std::move(r));
    }
    ref_area = resume(s, job.id).covered.area_m2();
  }

  std::mt19937 rng(20260101);
  std::uniform_int_distribution<int> delay_ms(150, 1500);
  const std::vector<std::string> args{tool,       "run",        "--job",      job_file,   "--gpkg",   crash,
                                      "--sections", kSections, "--duration", kDuration, "--speedup", "25",
                                      "--replay", "2",         "--progress", "--no-drop"};
  std::vector<double> losses;
  int integrity_ok = 0, ogr_ok = 0, kills = 0;
  std::printf("%-5s %-10s %-14s %-14s %-9s %-8s\n", "kill", "after_ms", "consumed_t", "committed_end", "loss_s", "records");
  while (kills < kKills) {
    Child c = spawn(args);
    std::string buf;
    double last_t = 0.0, resume_t = 0.0;
    const int wait = delay_ms(rng);
    const bool alive = pump(c.out, buf, last_t, resume_t,
                            std::chrono::steady_clock::now() + std::chrono::milliseconds(wait));
    kill(c.pid, SIGKILL);
    int status = 0;
    waitpid(c.pid, &status, 0);
    pump(c.out, buf, last_t, resume_t, std::chrono::steady_clock::now() + std::chrono::milliseconds(50));
    close(c.out);
    if (!alive) {
      std::printf("job finished before kill %d: lengthen the job\n", kills + 1);
      ++failures;
      break;
    }
    ++kills;
    const std::string integ = sqlite_check(crash);
    integrity_ok += integ == "ok";
    check(integ == "ok", fmt::format("kill {}: integrity_check: {}", kills, integ));
    if (have_ogrinfo) {
      const int rc = std::system(fmt::format("ogrinfo -ro -so {} as_applied >/dev/null 2>&1", crash).c_str());
      ogr_ok += rc == 0;
      check(rc == 0, fmt::format("kill {}: ogrinfo cannot open the file", kills));
    }
    // Lost = reference records whose interval started before what the writer had consumed, missing.
    GpkgStore s(crash, Crs{});
    std::set<Key> have;
    long dup = 0;
    for (const auto& r : s.read(job.id)) dup += !have.insert(key(r)).second;
    check(dup == 0, fmt::format("kill {}: {} duplicate records", kills, dup));
    double earliest_lost = last_t;
    for (const auto& [k, r] : reference)
      if (r.t_start_s < last_t && !have.count(k)) earliest_lost = std::min(earliest_lost, r.t_start_s);
    const double loss = last_t > 0.0 ? last_t - earliest_lost : 0.0;
    losses.push_back(loss);
    check(loss <= kInterval + kDt + 1e-6,
          fmt::format("kill {}: lost {:.3f} s of records, more than the stated {:.1f} s + one sample", kills, loss,
                      kInterval));
    std::printf("%-5d %-10d %-14.1f %-14.1f %-9.2f %-8zu\n", kills, wait, last_t > 0 ? last_t - 1767261600.0 : 0.0,
                s.last_t_end(job.id) > 0 ? s.last_t_end(job.id) - 1767261600.0 : 0.0, loss, have.size());
  }
  // Finish the job.
  {
    const std::string cmd = fmt::format("{} run --job {} --gpkg {} --sections {} --duration {} --speedup 0 --replay 2 >/dev/null",
                                        tool, job_file, crash, kSections, kDuration);
    check(std::system(cmd.c_str()) == 0, "final run");
  }
  GpkgStore s(crash, Crs{});
  const auto recs = s.read(job.id);
  std::set<Key> have;
  double swept = 0.0, volume = 0.0;
  for (const auto& r : recs) {
    have.insert(key(r));
    swept += r.area_m2;
    volume += r.volume_l;
  }
  const double area = resume(s, job.id).covered.area_m2();
  long missing = 0, extra = 0;
  for (const auto& [k, r] : reference) missing += !have.count(k);
  for (const auto& k : have) extra += !reference.count(k);
  const double overlap_m2 = swept - area;
  check(sqlite_check(crash) == "ok", "final integrity_check");
  check(missing == 0 && extra == 0, fmt::format("final: {} records missing, {} extra against the uninterrupted run", missing, extra));
  check(std::abs(area - ref_area) <= 1e-4 * ref_area, fmt::format("final area {:.1f} m² vs {:.1f} m²", area, ref_area));
  check(overlap_m2 <= 1e-4 * area, fmt::format("area recorded twice: {:.2f} m²", overlap_m2));
  check(std::abs(volume - ref_volume) <= 1e-4 * ref_volume, fmt::format("volume {:.3f} vs {:.3f} L", volume, ref_volume));

  const double max_loss = losses.empty() ? 0.0 : *std::max_element(losses.begin(), losses.end());
  double mean_loss = 0.0;
  for (double l : losses) mean_loss += l / static_cast<double>(losses.size());
  std::printf("\nkills %d; integrity_check ok %d/%d; ogrinfo ok %d/%d%s\n", kills, integrity_ok, kills, ogr_ok, kills,
              have_ogrinfo ? "" : " (ogrinfo not installed)");
  std::printf("loss per kill: mean %.2f s, max %.2f s (stated bound %.1f s interval + %.1f s sample)\n", mean_loss,
              max_loss, kInterval, kDt);
  std::printf("final: %zu records (uninterrupted run %zu), missing %ld, extra %ld\n", recs.size(), reference.size(),
              missing, extra);
  std::printf("treated area %.4f ha (uninterrupted %.4f ha), recorded twice %.3f m², volume %.2f L (uninterrupted %.2f L)\n",
              area * 1e-4, ref_area * 1e-4, overlap_m2, volume, ref_volume);
  std::printf("%s\n", failures == 0 ? "1 passed, 0 failed" : "0 passed, 1 failed");
  if (failures == 0) fs::remove_all(dir);
  return failures == 0 ? 0 : 1;
}
