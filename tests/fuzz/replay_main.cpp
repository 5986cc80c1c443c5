// A main() for the fuzz harnesses in the normal (g++) build: runs LLVMFuzzerTestOneInput once on
// every file named on the command line or found in a named directory (sorted, not recursive), so
// each seed corpus is a ctest regression test. libFuzzer's own main only exists with clang
// (-fsanitize=fuzzer), hence this hand-written stand-in; with -DSPRAY_FUZZ=ON under clang the
// harnesses link libFuzzer instead and the same ctest command line still works (-runs=0 DIR).
// Arguments starting with '-' are libFuzzer options and ignored here. Each input runs in a
// child process, so one finding (an abort) does not hide the next: the test lists every input
// that fails. SPRAY_FUZZ_REPLAY_INPROCESS=1 runs them in this process instead (for a debugger).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);
// Optional, as in libFuzzer.
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace {

// Runs one input; false if the harness aborted or exited non-zero.
bool run_one(const std::vector<uint8_t>& data, bool in_process) {
  // A copy in its own allocation, so ASan sees reads past the end as libFuzzer would.
  const auto call = [&] {
    std::vector<uint8_t> copy(data);
    LLVMFuzzerTestOneInput(copy.empty() ? nullptr : copy.data(), copy.size());
  };
  if (in_process) {
    call();
    return true;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("replay: fork");
    return false;
  }
  if (pid == 0) {
    call();
    std::fflush(nullptr);
    _exit(0);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::vector<std::filesystem::path> inputs_of(const std::filesystem::path& p, bool& ok) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(p, ec)) {
      if (e.is_regular_file(ec)) out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());  // a stable order makes a failure reproducible
  } else if (std::filesystem::is_regular_file(p, ec)) {
    out.push_back(p);
  } else {
    std::fprintf(stderr, "replay: no such file or directory: %s\n", p.c_str());
    ok = false;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize != nullptr) LLVMFuzzerInitialize(&argc, &argv);
  std::vector<std::filesystem::path> files;
  bool ok = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.empty() || a[0] == '-') continue;
    const auto more = inputs_of(a, ok);
    files.insert(files.end(), more.begin(), more.end());
  }
  if (!ok) return 2;
  if (files.empty()) {
    std::fprintf(stderr, "replay: no inputs (usage: %s CORPUS_DIR_OR_FILE...)\n", argv[0]);
    return 2;  // an empty corpus would make the regression test pass vacuously
  }
  const char* ip = std::getenv("SPRAY_FUZZ_REPLAY_INPROCESS");
  const bool in_process = ip != nullptr && ip[0] == '1';
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  std::size_t bytes = 0;
  double slowest_ms = 0.0;
  std::string slowest;
  std::vector<std::string> failed;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<uint8_t> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Printed before the run, so the harness' report follows the input's name.
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", f.c_str(), data.size());
    const auto t = clock::now();
    if (!run_one(data, in_process)) {
      std::fprintf(stderr, "replay: FAILED %s\n", f.c_str());
      failed.push_back(f.string());
    }
    const double ms = std::chrono::duration<double, std::milli>(clock::now() - t).count();
    if (ms > slowest_ms) {
      slowest_ms = ms;
      slowest = f.filename().string();
    }
    bytes += data.size();
  }
  const double total_ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
  std::printf("replay: %zu inputs, %zu bytes, %.1f ms (slowest %s: %.1f ms), %zu failed\n",
              files.size(), bytes, total_ms, slowest.c_str(), slowest_ms, failed.size());
  for (const auto& f : failed) std::printf("replay: failed: %s\n", f.c_str());
  return failed.empty() ? 0 : 1;
}
