#include "spray/daemon/rt_setup.hpp"

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <ctime>
#include <functional>
#include <thread>
#include <stdexcept>
#include <string>

using spray::daemon::apply_realtime_setup;
using spray::daemon::RtReport;
using spray::daemon::RtSettings;
using spray::daemon::RtSetupError;
using spray::daemon::validate_rt_settings;

namespace {

struct ChildResult {
  int exit_code = -1;
  std::string text;  // what the child wrote: exception message or report summary
};

// Real-time settings change the whole process (and dropping root is one-way), so every case
// runs in a forked child that reports back through a pipe and its exit code.
ChildResult run_in_child(const std::function<int(std::string&)>& body) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string text;
    int code = 99;
    try {
      code = body(text);
    } catch (const std::exception& e) {
      text = std::string("unexpected exception: ") + e.what();
      code = 98;
    }
    const auto n = write(fds[1], text.data(), text.size());
    (void)n;
    _exit(code);
  }
  close(fds[1]);
  ChildResult r;
  char buf[512];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) r.text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

constexpr int kCannotRaiseLimit = 77;  // child exit code: this machine forbids the set-up

// Drop every capability the way a service user has none: set the rlimits, then leave root.
// Raising a hard limit needs CAP_SYS_RESOURCE, which some containers withhold.
int become_nobody(rlim_t rtprio_limit, rlim_t memlock_limit_bytes) {
  const rlimit rt{rtprio_limit, rtprio_limit};
  const rlimit mem{memlock_limit_bytes, memlock_limit_bytes};
  if (setrlimit(RLIMIT_RTPRIO, &rt) != 0 || setrlimit(RLIMIT_MEMLOCK, &mem) != 0) {
    return kCannotRaiseLimit;
  }
  return (setgid(65534) == 0 && setuid(65534) == 0 && geteuid() == 65534) ? 0 : 10;
}

RtSettings small_settings() {
  RtSettings s;
  s.prefault_stack_bytes = 64 * 1024;
  s.prefault_heap_bytes = 1024 * 1024;
  return s;
}

}  // namespace

TEST(RtSettings, ValidationNamesTheParameter) {
  RtSettings s;
  s.priority = 0;
  try {
    validate_rt_settings(s);
    FAIL() << "priority 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("loop.priority"), std::string::npos) << e.what();
  }
  s.priority = 100;
  EXPECT_THROW(validate_rt_settings(s), std::invalid_argument);
  s.priority = 80;
  EXPECT_NO_THROW(validate_rt_settings(s));
  s.cpu_affinity = -2;
  EXPECT_THROW(validate_rt_settings(s), std::invalid_argument);
  s.cpu_affinity = -1;
  s.prefault_heap_bytes = std::size_t{4} << 30;
  EXPECT_THROW(validate_rt_settings(s), std::invalid_argument);
  RtSettings disabled;
  disabled.enabled = false;
  disabled.priority = 0;  // ignored when disabled
  EXPECT_NO_THROW(validate_rt_settings(disabled));
}

TEST(RtSetup, DisabledChangesNothing) {
  const auto r = run_in_child([](std::string& text) {
    RtSettings s = small_settings();
    s.enabled = false;
    const RtReport rep = apply_realtime_setup(s);
    text = rep.summary();
    return (!rep.fifo && sched_getscheduler(0) == SCHED_OTHER) ? 0 : 1;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("disabled"), std::string::npos) << r.text;
}

// Set-up on a thread of its own with an explicit stack, as the daemon's loop thread; 0 = all good.
static int fifo_locked_pinned_check(std::string& text) {
  RtSettings s = small_settings();
  s.priority = 80;
  s.cpu_affinity = 0;
  const RtReport rep = apply_realtime_setup(s);
  text = rep.summary();
  for (const auto& w : rep.warnings) text += "; " + w;
  sched_param p{};
  sched_getparam(0, &p);
  cpu_set_t set;
  CPU_ZERO(&set);
  sched_getaffinity(0, sizeof set, &set);
  if (sched_getscheduler(0) != SCHED_FIFO || p.sched_priority != 80) return 1;
  if (!rep.fifo || rep.priority != 80 || !rep.memory_locked || !rep.malloc_tuned) return 2;
  if (CPU_COUNT(&set) != 1 || !CPU_ISSET(0, &set) || rep.cpu != 0) return 3;
  if (rep.stack_prefaulted_bytes != s.prefault_stack_bytes ||
      rep.heap_prefaulted_bytes != s.prefault_heap_bytes || !rep.warnings.empty())
    return 4;
  // MCL_FUTURE | MCL_ONFAULT: a new mapping costs nothing until touched, then stays.
  auto* m = static_cast<unsigned char*>(
      mmap(nullptr, 1 << 20, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
  unsigned char vec[256];
  if (m == MAP_FAILED || mincore(m, 1 << 20, vec) != 0) return 5;
  if (rep.lock_on_fault && (vec[0] & 1) != 0) return 6;
  m[0] = 1;
  if (mincore(m, 1 << 20, vec) != 0 || (vec[0] & 1) == 0) return 7;
  // The loop's working set is resident as a whole: the libc and libm pages the loop may call
  // into, and this thread's whole stack, touched or not.
  if (rep.lock_on_fault) {
    if (rep.working_set_locked_bytes < (1u << 20)) return 8;
    const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    auto resident = [&](const void* addr) {
      auto a = reinterpret_cast<uintptr_t>(addr) & ~(uintptr_t{page} - 1);
      unsigned char v = 0;
      return mincore(reinterpret_cast<void*>(a), page, &v) == 0 && (v & 1) != 0;
    };
    if (!resident(reinterpret_cast<const void*>(&clock_nanosleep))) return 9;
    pthread_attr_t attr;
    void* lo = nullptr;
    std::size_t size = 0;
    if (pthread_getattr_np(pthread_self(), &attr) != 0) return 10;
    pthread_attr_getstack(&attr, &lo, &size);
    pthread_attr_destroy(&attr);
    if (!resident(lo)) return 11;  // the far end of the stack, never touched by this test
  }
  return 0;
}

TEST(RtSetup, AsRootAchievesFifoLockedMemoryAndPinning) {
  if (!spray::daemon::memory_lock_possible_in_this_build()) GTEST_SKIP() << "sanitizer build: no mlockall, no mallopt";
  if (geteuid() != 0) GTEST_SKIP() << "needs root (CAP_SYS_NICE)";
  const auto r = run_in_child([](std::string& out) {
    int code = 99;
    spray::daemon::SizedThread t("rt-test", 256 * 1024, [&] { code = fifo_locked_pinned_check(out); });
    t.join();
    return code;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("SCHED_FIFO 80"), std::string::npos) << r.text;
}

TEST(RtSetup, WithoutPermissionThrowsWithAClearMessage) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to drop to nobody";
  const auto r = run_in_child([](std::string& text) {
    if (const int rc = become_nobody(0, 0); rc != 0) return rc;
    RtSettings s = small_settings();
    s.lock_memory = false;
    try {
      apply_realtime_setup(s);
    } catch (const RtSetupError& e) {
      text = e.what();
      return sched_getscheduler(0) == SCHED_OTHER ? 0 : 2;
    }
    return 1;
  });
  ASSERT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("SCHED_FIFO priority 80 not permitted (EPERM"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("CAP_SYS_NICE"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("LimitRTPRIO=80"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("loop.allow_non_rt = true"), std::string::npos) << r.text;
}

TEST(RtSetup, WithoutPermissionDegradesWhenAllowedAndSaysSo) {
  if (!spray::daemon::memory_lock_possible_in_this_build()) GTEST_SKIP() << "sanitizer build: no mlockall, no mallopt";
  if (geteuid() != 0) GTEST_SKIP() << "needs root to drop to nobody";
  const auto r = run_in_child([](std::string& text) {
    if (const int rc = become_nobody(0, 0); rc != 0) return rc;
    RtSettings s = small_settings();
    s.allow_non_rt = true;  // mlockall also fails (RLIMIT_MEMLOCK 0): degrades too
    const RtReport rep = apply_realtime_setup(s);
    for (const auto& w : rep.warnings) text += w + "\n";
    if (rep.fifo || rep.memory_locked || sched_getscheduler(0) != SCHED_OTHER) return 1;
    if (rep.warnings.size() != 2) return 2;
    return rep.heap_prefaulted_bytes == s.prefault_heap_bytes ? 0 : 3;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("EPERM"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("normal priority (SCHED_OTHER)"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("mlockall"), std::string::npos) << r.text;
}

TEST(RtSetup, RtprioRlimitAloneIsEnoughWithoutCapabilities) {
  if (!spray::daemon::memory_lock_possible_in_this_build()) GTEST_SKIP() << "sanitizer build: no mlockall, no mallopt";
  // What the systemd unit relies on: LimitRTPRIO=/LimitMEMLOCK= instead of CAP_SYS_NICE.
  if (geteuid() != 0) GTEST_SKIP() << "needs root to drop to nobody";
  const auto r = run_in_child([](std::string& text) {
    if (const int rc = become_nobody(80, RLIM_INFINITY); rc != 0) {
      text = "cannot raise RLIMIT_RTPRIO/RLIMIT_MEMLOCK here (no CAP_SYS_RESOURCE)";
      return rc;
    }
    RtSettings s = small_settings();
    s.priority = 80;
    const RtReport rep = apply_realtime_setup(s);
    text = rep.summary();
    if (!rep.fifo || !rep.memory_locked || sched_getscheduler(0) != SCHED_FIFO) return 1;
    s.priority = 81;  // above the limit
    try {
      apply_realtime_setup(s);
    } catch (const RtSetupError& e) {
      text = e.what();
      return 0;
    }
    return 2;
  });
  if (r.exit_code == kCannotRaiseLimit) GTEST_SKIP() << r.text;
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("RLIMIT_RTPRIO is 80"), std::string::npos) << r.text;
}

TEST(RtSetup, MissingCpuIsAnErrorEvenWhenNonRtIsAllowed) {
  const auto r = run_in_child([](std::string& text) {
    RtSettings s = small_settings();
    s.allow_non_rt = true;
    s.cpu_affinity = CPU_SETSIZE - 1;
    try {
      apply_realtime_setup(s);
    } catch (const RtSetupError& e) {
      text = e.what();
      return 0;
    }
    return 1;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("loop.cpu ="), std::string::npos) << r.text;
}

TEST(RtSetup, StackPrefaultLargerThanTheStackIsRejected) {
  const auto r = run_in_child([](std::string& text) {
    RtSettings s = small_settings();
    s.allow_non_rt = true;
    s.prefault_stack_bytes = std::size_t{512} << 20;
    try {
      apply_realtime_setup(s);
    } catch (const std::invalid_argument& e) {
      text = e.what();
      return sched_getscheduler(0) == SCHED_OTHER ? 0 : 2;  // rejected before any change
    }
    return 1;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("loop.prefault_stack_kib"), std::string::npos) << r.text;
}

TEST(SizedThread, RunsWithTheRequestedStackAndName) {
  std::size_t stack = 0;
  char name[16] = {};
  spray::daemon::SizedThread t("spray-test-thread-long", 192 * 1024, [&] {
    pthread_attr_t attr;
    if (pthread_getattr_np(pthread_self(), &attr) == 0) {
      pthread_attr_getstacksize(&attr, &stack);
      pthread_attr_destroy(&attr);
    }
    pthread_getname_np(pthread_self(), name, sizeof name);
  });
  t.join();
  if (spray::daemon::memory_lock_possible_in_this_build()) EXPECT_EQ(stack, 192u * 1024u);
  else EXPECT_GE(stack, spray::daemon::SizedThread::kSanitizerMinStackBytes);
  EXPECT_STREQ(name, "spray-test-thre");  // cut to Linux's 15 characters
}

TEST(ProcessMemory, ThreadsWithoutAttributesGetTheConfiguredStack) {
  if (!spray::daemon::memory_lock_possible_in_this_build()) GTEST_SKIP() << "sanitizer build: stacks left alone";
  const auto r = run_in_child([](std::string& text) {
    RtSettings s;
    s.thread_stack_bytes = 128 * 1024;
    const auto rep = spray::daemon::prepare_process_memory(s);
    text = std::to_string(rep.default_stack_bytes);
    std::size_t stack = 0;
    std::thread t([&] {  // std::thread passes no attributes: the process default applies
      pthread_attr_t attr;
      if (pthread_getattr_np(pthread_self(), &attr) == 0) {
        pthread_attr_getstacksize(&attr, &stack);
        pthread_attr_destroy(&attr);
      }
    });
    t.join();
    text += " " + std::to_string(stack);
    return rep.single_arena && rep.default_stack_bytes == s.thread_stack_bytes &&
                   stack == s.thread_stack_bytes
               ? 0
               : 1;
  });
  EXPECT_EQ(r.exit_code, 0) << r.text;
}

[[gnu::noinline]] int deep_frames(int depth) {
  volatile unsigned char frame[1024];
  for (auto& b : frame) b = static_cast<unsigned char>(depth);
  return depth == 0 ? frame[0] : deep_frames(depth - 1) + frame[1];
}

TEST(LoopStack, DepthIsMeasuredFromThePaintedRegion) {
  if (!spray::daemon::memory_lock_possible_in_this_build()) GTEST_SKIP() << "sanitizer build: not painted";
  int64_t shallow = -1, deep = -1;
  spray::daemon::SizedThread t("stack-test", 512 * 1024, [&] {
    RtSettings s;
    s.enabled = true;
    s.lock_memory = false;
    s.allow_non_rt = true;  // SCHED_FIFO may be refused here: only the stack matters
    s.prefault_stack_bytes = 128 * 1024;
    s.prefault_heap_bytes = 0;
    const RtReport rep = apply_realtime_setup(s);
    shallow = spray::daemon::loop_stack_used_bytes(rep);
    (void)deep_frames(40);  // about 40 KiB deeper
    deep = spray::daemon::loop_stack_used_bytes(rep);
  });
  t.join();
  ASSERT_GT(shallow, 0);
  EXPECT_GE(deep, shallow + 32 * 1024);  // 40 frames of >= 1 KiB below the set-up's own depth
  EXPECT_LT(deep, 128 * 1024);
}

TEST(ProcStatus, ReadsMemoryFieldsInKib) {
  EXPECT_GT(spray::daemon::proc_status_kib("VmHWM"), 0);
  EXPECT_GE(spray::daemon::proc_status_kib("VmLck"), 0);
  EXPECT_EQ(spray::daemon::proc_status_kib("NoSuchField"), -1);
}

// PM QoS request (CpuLatencyRequest): a regular file stands in for /dev/cpu_dma_latency, so the
// value written and the fd kept open can be checked without privileges.
namespace {
std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() /
          (std::string(name) + "-" + std::to_string(getpid())))
      .string();
}
}  // namespace

TEST(CpuLatencyRequest, WritesTheBinaryValueAndHoldsTheFileOpen) {
  const std::string path = temp_path("cpu_dma_latency");
  { std::ofstream(path).put('\0'); }
  std::vector<std::string> warnings;
  {
    spray::daemon::CpuLatencyRequest req(7, path, warnings);
    EXPECT_TRUE(req.held());
    EXPECT_EQ(req.latency_us(), 7);
    EXPECT_TRUE(warnings.empty());
    std::ifstream in(path, std::ios::binary);
    int32_t v = -1;
    in.read(reinterpret_cast<char*>(&v), sizeof v);
    EXPECT_EQ(v, 7);
    spray::daemon::CpuLatencyRequest moved = std::move(req);
    EXPECT_FALSE(req.held());  // NOLINT(bugprone-use-after-move): the move hands it over
    EXPECT_TRUE(moved.held());
  }
  std::filesystem::remove(path);
}

TEST(CpuLatencyRequest, MissingDeviceIsAWarningWithTheReason) {
  std::vector<std::string> warnings;
  spray::daemon::CpuLatencyRequest req(0, "/nonexistent/cpu_dma_latency", warnings);
  EXPECT_FALSE(req.held());
  EXPECT_EQ(req.latency_us(), -1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("/nonexistent/cpu_dma_latency"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("No such file"), std::string::npos) << warnings[0];
}

TEST(CpuLatencyRequest, NegativeMeansNoRequestAndNoWarning) {
  std::vector<std::string> warnings;
  spray::daemon::CpuLatencyRequest req(-1, "/nonexistent/cpu_dma_latency", warnings);
  EXPECT_FALSE(req.held());
  EXPECT_TRUE(warnings.empty());
}

TEST(CpuLatencyRequest, RefusedDeviceIsAWarning) {
  // A read-only file refuses the write-open as a device without permission does (EACCES), unless
  // we are root, who may open anything: then run the check as nobody.
  const std::string path = temp_path("cpu_dma_latency_ro");
  { std::ofstream(path).put('\0'); }
  chmod(path.c_str(), 0444);
  const auto r = run_in_child([&path](std::string& text) {
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) return kCannotRaiseLimit;
    std::vector<std::string> warnings;
    spray::daemon::CpuLatencyRequest req(0, path, warnings);
    text = warnings.empty() ? "no warning" : warnings[0];
    return (!req.held() && warnings.size() == 1) ? 0 : 1;
  });
  std::filesystem::remove(path);
  if (r.exit_code == kCannotRaiseLimit) GTEST_SKIP() << "cannot drop root here";
  EXPECT_EQ(r.exit_code, 0) << r.text;
  EXPECT_NE(r.text.find("EACCES"), std::string::npos) << r.text;
}
