#include "spray/daemon/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>
#include <fmt/format.h>

namespace spray::daemon {

LatencyHistogram::LatencyHistogram() {
  for (std::size_t k = 0; k <= kLogBuckets; ++k) {
    const double exponent = static_cast<double>(k) / static_cast<double>(kLogBucketsPerDecade);
    log_edges_ns_[k] = std::llround(static_cast<double>(kLinearLimitNs) * std::pow(10.0, exponent));
  }
  log_edges_ns_[kLogBuckets] = kLogLimitNs;  // exact, whatever pow rounded to
}

std::size_t LatencyHistogram::bucket_index(int64_t latency_ns) const noexcept {
  if (latency_ns < 0) latency_ns = 0;
  if (latency_ns < kLinearLimitNs) return static_cast<std::size_t>(latency_ns / kLinearResolutionNs);
  if (latency_ns >= kLogLimitNs) return kBuckets - 1;
  // First edge greater than the value; the bucket is the one below it.
  const auto it = std::upper_bound(log_edges_ns_.begin(), log_edges_ns_.end(), latency_ns);
  return kLinearBuckets + static_cast<std::size_t>(it - log_edges_ns_.begin()) - 1;
}

int64_t LatencyHistogram::bucket_lower_ns(std::size_t i) const noexcept {
  if (i < kLinearBuckets) return static_cast<int64_t>(i) * kLinearResolutionNs;
  if (i < kBuckets) return log_edges_ns_[i - kLinearBuckets];
  return kLogLimitNs;
}

int64_t LatencyHistogram::bucket_upper_ns(std::size_t i) const noexcept {
  if (i < kLinearBuckets) return static_cast<int64_t>(i + 1) * kLinearResolutionNs;
  if (i < kBuckets - 1) return log_edges_ns_[i - kLinearBuckets + 1];
  return std::max(max_ns(), kLogLimitNs);
}

void LatencyHistogram::record(int64_t latency_ns) noexcept {
  if (latency_ns < 0) {
    latency_ns = 0;
    ++clamped_;
  }
  ++counts_[bucket_index(latency_ns)];
  if (count_ == 0 || latency_ns > max_ns_) max_ns_ = latency_ns;
  if (count_ == 0 || latency_ns < min_ns_) min_ns_ = latency_ns;
  ++count_;
  sum_ns_ += static_cast<double>(latency_ns);
}

void LatencyHistogram::reset() noexcept {
  counts_.fill(0);
  count_ = clamped_ = 0;
  max_ns_ = min_ns_ = 0;
  sum_ns_ = 0;
}

void LatencyHistogram::merge(const LatencyHistogram& other) noexcept {
  if (other.count_ == 0) return;
  for (std::size_t i = 0; i < kBuckets; ++i) counts_[i] += other.counts_[i];
  max_ns_ = count_ ? std::max(max_ns_, other.max_ns_) : other.max_ns_;
  min_ns_ = count_ ? std::min(min_ns_, other.min_ns_) : other.min_ns_;
  count_ += other.count_;
  clamped_ += other.clamped_;
  sum_ns_ += other.sum_ns_;
}

double LatencyHistogram::mean_ns() const noexcept {
  return count_ ? sum_ns_ / static_cast<double>(count_) : 0.0;
}

int64_t LatencyHistogram::percentile_ns(double q) const noexcept {
  if (count_ == 0 || !(q >= 0.0)) return 0;  // !(q >= 0) also catches NaN
  if (q >= 1.0) return max_ns_;
  // Nearest-rank: the smallest value with at least ceil(q * n) samples at or below it.
  auto rank = static_cast<uint64_t>(std::ceil(q * static_cast<double>(count_)));
  rank = std::clamp<uint64_t>(rank, 1, count_);
  uint64_t seen = 0;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    seen += counts_[i];
    if (seen >= rank) return std::min(bucket_upper_ns(i), max_ns_);
  }
  return max_ns_;
}

std::string LatencyHistogram::summary_text() const {
  return fmt::format("n={} p50={:.1f}us p99={:.1f}us p99.9={:.1f}us max={:.1f}us mean={:.1f}us",
                     count_, static_cast<double>(percentile_ns(0.5)) / 1e3,
                     static_cast<double>(percentile_ns(0.99)) / 1e3,
                     static_cast<double>(percentile_ns(0.999)) / 1e3,
                     static_cast<double>(max_ns()) / 1e3, mean_ns() / 1e3);
}

std::string LatencyHistogram::to_json() const {
  nlohmann::json j;
  j["count"] = count_;
  j["clamped"] = clamped_;
  j["min_ns"] = min_ns();
  j["mean_ns"] = mean_ns();
  j["p50_ns"] = percentile_ns(0.5);
  j["p99_ns"] = percentile_ns(0.99);
  j["p999_ns"] = percentile_ns(0.999);
  j["max_ns"] = max_ns();
  auto buckets = nlohmann::json::array();
  for (std::size_t i = 0; i < kBuckets; ++i) {
    if (counts_[i] == 0) continue;
    buckets.push_back({{"lower_ns", bucket_lower_ns(i)}, {"upper_ns", bucket_upper_ns(i)},
                       {"count", counts_[i]}});
  }
  j["buckets"] = std::move(buckets);
  return j.dump();
}

}  // namespace spray::daemon
