// Cost of the field planner per GNSS fix and its memory, as a function of the field's size:
// a square field of A ha with a 10 × 10 grid of rate zones, a 36 m boom of 64 sections, passes
// at 2.8 m/s, fixes at 10 Hz. Each fix paints the coverage (the sections' state) and plans, as
// spray-task does. Prints per-fix work p50 / p99 / max (thread CPU time of paint + plan)
// and the process's peak RSS. Work is the thread's CPU time (CLOCK_THREAD_CPUTIME_ID). Usage: spray-field-cost [ha ...] (default 1 10 100). Run each
// size in its own process for a clean RSS: spray-field-cost 100.
#include <sys/resource.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "spray/field/section_planner.hpp"

using namespace spray::field;

namespace {
Polygon rect(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}}; }

// The thread's CPU time: the work itself, not the time other processes held the CPU.
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

void run(double ha) {
  const double side = std::sqrt(ha * 1e4);
  std::vector<Zone> zones;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      zones.push_back({rect(side * i / 10, side * j / 10, side * (i + 1) / 10, side * (j + 1) / 10),
                       150.0 + 10.0 * ((i + j) % 10), "z"});
  FieldMap map({rect(0, 0, side, side)}, zones, 200.0);
  BoomFootprint boom(BoomGeometry{std::vector<double>(64, 36.0 / 64), 2.0, 0.0});
  SectionControlParams params;
  SectionPlanner planner(map, boom, params);
  CoverageMap cov(0.1);
  cov.reserve_for_area(map.area_m2());
  Leads leads;
  leads.section_open_s = leads.section_close_s = 0.5;
  leads.rate_s = 0.8;
  const double v = 2.8, dt = 0.1;
  std::vector<double> work_us;
  Vec2 prev{};
  double prev_h = 0;
  bool have = false;
  double t = 0;
  SectionMask actual = 0;
  std::vector<TimedSections> pending;
  // Passes north and south, 36 m apart, from 10 m outside to 10 m outside.
  for (int pass = 0; (pass + 0.5) * 36.0 < side; ++pass) {
    const double x = (pass + 0.5) * 36.0;
    const bool north = pass % 2 == 0;
    const double h = north ? 0.0 : M_PI;
    for (double s = -10; s <= side + 10; s += v * dt, t += dt) {
      const Vec2 p{x, north ? s : side - s};
      // The valves do what was planned, at its time (ideal: the cost, not the figures).
      while (!pending.empty() && pending.front().t_s <= t) {
        actual = pending.front().mask;
        pending.erase(pending.begin());
      }
      const double t0 = thread_cpu_us();
      if (have) paint_coverage(cov, boom, prev, prev_h, p, h, actual);
      const PlanOutput out = planner.plan({t, p, h, v}, cov, leads, {});
      const double t1 = thread_cpu_us();
      pending.insert(pending.end(), out.sections.begin(), out.sections.end());
      work_us.push_back(t1 - t0);
      prev = p;
      prev_h = h;
      have = true;
    }
    have = false;  // the turn is not painted
  }
  std::sort(work_us.begin(), work_us.end());
  auto q = [&](double f) { return work_us[static_cast<std::size_t>(f * static_cast<double>(work_us.size() - 1))]; };
  std::printf("| %.0f ha | 64 | %zu | %.1f | %.1f | %.1f | %.1f | %zu | %ld |\n", ha, work_us.size(), q(0.5), q(0.99),
              work_us.back(), static_cast<double>(cov.memory_bytes()) / 1048576.0, cov.tiles(), peak_rss_kib() / 1024);
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atof(argv[i]));
  if (sizes.empty()) sizes = {1, 10, 100};
  std::printf("| field | sections | fixes | work p50 µs | p99 µs | max µs | coverage MiB | tiles | peak RSS MiB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (double ha : sizes) run(ha);
  return 0;
}
