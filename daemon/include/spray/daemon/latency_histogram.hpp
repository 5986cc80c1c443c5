#pragma once
// Fixed-bucket latency histogram for the real-time loop: record() is O(log 31), never allocates,
// never throws. 1 µs buckets up to 1 ms, then 10 log-spaced buckets per decade up to 1 s, plus an
// overflow bucket. Percentiles report the upper edge of the bucket holding the rank (clamped to
// the true maximum), so they never understate a latency.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace spray::daemon {

class LatencyHistogram {
 public:
  static constexpr int64_t kLinearResolutionNs = 1'000;      // 1 µs
  static constexpr std::size_t kLinearBuckets = 1'000;       // [0, 1 ms)
  static constexpr std::size_t kLogBucketsPerDecade = 10;
  static constexpr std::size_t kLogBuckets = 3 * kLogBucketsPerDecade;  // [1 ms, 1 s)
  static constexpr std::size_t kBuckets = kLinearBuckets + kLogBuckets + 1;  // + overflow (>= 1 s)
  static constexpr int64_t kLinearLimitNs = kLinearResolutionNs * static_cast<int64_t>(kLinearBuckets);
  static constexpr int64_t kLogLimitNs = 1'000'000'000;

  LatencyHistogram();

  // Negative samples (woke before the deadline) are clamped to 0 and counted in clamped().
  void record(int64_t latency_ns) noexcept;
  void reset() noexcept;
  void merge(const LatencyHistogram& other) noexcept;

  uint64_t count() const noexcept { return count_; }
  uint64_t clamped() const noexcept { return clamped_; }
  int64_t max_ns() const noexcept { return count_ ? max_ns_ : 0; }
  int64_t min_ns() const noexcept { return count_ ? min_ns_ : 0; }
  double mean_ns() const noexcept;
  // q in [0, 1]; 0 when empty. percentile_ns(0.5) = p50, 0.99 = p99, 0.999 = p99.9.
  int64_t percentile_ns(double q) const noexcept;

  // Bucket i covers [bucket_lower_ns(i), bucket_upper_ns(i)); the last one is open-ended
  // (its upper edge is reported as max_ns()).
  std::size_t bucket_count() const noexcept { return kBuckets; }
  uint64_t bucket_value(std::size_t i) const noexcept { return i < kBuckets ? counts_[i] : 0; }
  int64_t bucket_lower_ns(std::size_t i) const noexcept;
  int64_t bucket_upper_ns(std::size_t i) const noexcept;
  std::size_t bucket_index(int64_t latency_ns) const noexcept;

  // Off the RT path (allocate): one-line summary in µs, and JSON with the non-empty buckets.
  std::string summary_text() const;
  std::string to_json() const;

 private:
  std::array<uint64_t, kBuckets> counts_{};
  std::array<int64_t, kLogBuckets + 1> log_edges_ns_{};  // log_edges_ns_[0] = 1 ms ... [30] = 1 s
  uint64_t count_ = 0;
  uint64_t clamped_ = 0;
  int64_t max_ns_ = 0;
  int64_t min_ns_ = 0;
  double sum_ns_ = 0;
};

}  // namespace spray::daemon
