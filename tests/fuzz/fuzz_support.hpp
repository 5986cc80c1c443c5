#pragma once
// Shared pieces of the fuzz harnesses: where the shipped config/ lives, a reader that turns the
// fuzzer's bytes into typed fields without running past the input, and the one way a harness
// reports a broken contract (abort: libFuzzer saves the input, replay_main stops on it).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <typeinfo>

#ifndef SPRAY_FUZZ_SOURCE_DIR
#define SPRAY_FUZZ_SOURCE_DIR "."
#endif

namespace spray::fuzz {

// The source tree (config/*.dbc, *.toml): $SPRAY_SOURCE_DIR, else the one the build came from.
inline std::string source_dir() {
  const char* e = std::getenv("SPRAY_SOURCE_DIR");
  return (e != nullptr && *e != '\0') ? std::string(e) : std::string(SPRAY_FUZZ_SOURCE_DIR);
}

// SPRAY_FUZZ_VERBOSE=1: the harnesses say how far each input got (for writing seeds).
inline bool verbose() {
  static const bool on = [] {
    const char* e = std::getenv("SPRAY_FUZZ_VERBOSE");
    return e != nullptr && e[0] == '1';
  }();
  return on;
}

// A contract the code under test broke. The message is printed before the abort so that the
// crash report says what was wrong, not only where.
[[noreturn]] inline void finding(const char* harness, const std::string& what) {
  std::fprintf(stderr, "\n==== FUZZ FINDING in %s: %.2000s\n", harness, what.c_str());
  std::fflush(stderr);
  std::abort();
}

// An exception nobody documented: name its dynamic type too.
[[noreturn]] inline void undocumented(const char* harness, const char* where, const std::exception& e) {
  finding(harness, std::string(where) + " threw an undocumented " + typeid(e).name() + ": " + e.what());
}

inline bool starts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

// Little-endian fields from the input; past the end every read gives zeros.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::size_t remaining() const { return size_ - pos_; }
  bool empty() const { return pos_ >= size_; }

  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(u8()) << (8 * i);
    return v;
  }
  uint64_t u64() {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(u8()) << (8 * i);
    return v;
  }
  double f64() {  // any bit pattern: NaN, infinities, subnormals included
    const uint64_t b = u64();
    double d = 0;
    std::memcpy(&d, &b, sizeof d);
    return d;
  }
  void bytes(void* out, std::size_t n) {
    auto* o = static_cast<uint8_t*>(out);
    for (std::size_t i = 0; i < n; ++i) o[i] = u8();
  }
  std::string_view rest() {
    const std::string_view s(reinterpret_cast<const char*>(data_) + pos_, remaining());
    pos_ = size_;
    return s;
  }

 private:
  const uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace spray::fuzz
