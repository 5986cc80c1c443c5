#include "spray/daemon/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

using spray::daemon::LatencyHistogram;

TEST(LatencyHistogram, EmptyReportsZero) {
  LatencyHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile_ns(0.5), 0);
  EXPECT_EQ(h.percentile_ns(0.999), 0);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_EQ(h.mean_ns(), 0.0);
}

TEST(LatencyHistogram, LinearBucketsAreOneMicrosecond) {
  LatencyHistogram h;
  EXPECT_EQ(h.bucket_index(0), 0u);
  EXPECT_EQ(h.bucket_index(999), 0u);
  EXPECT_EQ(h.bucket_index(1'000), 1u);
  EXPECT_EQ(h.bucket_index(999'999), 999u);
  EXPECT_EQ(h.bucket_lower_ns(7), 7'000);
  EXPECT_EQ(h.bucket_upper_ns(7), 8'000);
}

TEST(LatencyHistogram, LogBucketsCoverOneMillisecondToOneSecond) {
  LatencyHistogram h;
  EXPECT_EQ(h.bucket_index(1'000'000), LatencyHistogram::kLinearBuckets);
  EXPECT_EQ(h.bucket_lower_ns(LatencyHistogram::kLinearBuckets), 1'000'000);
  // 10 buckets per decade: 10 ms starts the 11th log bucket.
  EXPECT_EQ(h.bucket_index(10'000'000), LatencyHistogram::kLinearBuckets + 10);
  EXPECT_EQ(h.bucket_index(999'999'999), LatencyHistogram::kBuckets - 2);
  EXPECT_EQ(h.bucket_index(1'000'000'000), LatencyHistogram::kBuckets - 1);
  EXPECT_EQ(h.bucket_index(50'000'000'000), LatencyHistogram::kBuckets - 1);
  for (std::size_t i = 0; i + 1 < h.bucket_count(); ++i) {
    EXPECT_LT(h.bucket_lower_ns(i), h.bucket_upper_ns(i)) << i;
    EXPECT_EQ(h.bucket_upper_ns(i), h.bucket_lower_ns(i + 1)) << i;
    EXPECT_EQ(h.bucket_index(h.bucket_lower_ns(i)), i);
    EXPECT_EQ(h.bucket_index(h.bucket_upper_ns(i) - 1), i);
  }
}

TEST(LatencyHistogram, MedianOfUniformMicroseconds) {
  LatencyHistogram h;
  for (int i = 0; i < 1000; ++i) h.record(int64_t{i} * 1'000);
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.percentile_ns(0.5), 500'000);   // 500th value is 499 µs, its bucket ends at 500 µs
  EXPECT_EQ(h.max_ns(), 999'000);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 499'500.0);
}

TEST(LatencyHistogram, TailPercentilesSeeRareLateWakeups) {
  LatencyHistogram h;
  for (int i = 0; i < 990; ++i) h.record(10'200);
  for (int i = 0; i < 10; ++i) h.record(5'000'000);
  EXPECT_EQ(h.percentile_ns(0.5), 11'000);
  EXPECT_EQ(h.percentile_ns(0.99), 11'000);
  EXPECT_EQ(h.percentile_ns(0.999), 5'000'000);  // clamped to the real maximum
  EXPECT_EQ(h.max_ns(), 5'000'000);
}

TEST(LatencyHistogram, PercentileNeverUnderstatesAndIsTight) {
  std::mt19937_64 rng(42);
  std::lognormal_distribution<double> dist(9.0, 1.5);  // median ~8 µs, long tail
  LatencyHistogram h;
  std::vector<int64_t> values;
  for (int i = 0; i < 20'000; ++i) {
    const auto v = static_cast<int64_t>(dist(rng));
    values.push_back(v);
    h.record(v);
  }
  std::sort(values.begin(), values.end());
  for (const double q : {0.5, 0.9, 0.99, 0.999}) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
    const int64_t truth = values[rank - 1];
    const int64_t est = h.percentile_ns(q);
    EXPECT_GE(est, truth) << q;
    EXPECT_LE(est, std::max<int64_t>(truth + 1'000, static_cast<int64_t>(static_cast<double>(truth) * 1.26)))
        << q;
  }
  EXPECT_EQ(h.percentile_ns(1.0), values.back());
}

TEST(LatencyHistogram, NegativeSamplesClampToZero) {
  LatencyHistogram h;
  h.record(-5'000);
  EXPECT_EQ(h.count(), 1u);
  EXPECT_EQ(h.clamped(), 1u);
  EXPECT_EQ(h.bucket_value(0), 1u);
  EXPECT_EQ(h.max_ns(), 0);
}

TEST(LatencyHistogram, MergeAndReset) {
  LatencyHistogram a, b;
  a.record(2'000);
  b.record(30'000'000);
  b.record(3'000);
  a.merge(b);
  EXPECT_EQ(a.count(), 3u);
  EXPECT_EQ(a.max_ns(), 30'000'000);
  EXPECT_EQ(a.min_ns(), 2'000);
  a.reset();
  EXPECT_EQ(a.count(), 0u);
  EXPECT_EQ(a.percentile_ns(0.99), 0);
  for (std::size_t i = 0; i < a.bucket_count(); ++i) ASSERT_EQ(a.bucket_value(i), 0u);
}

TEST(LatencyHistogram, DumpsTextAndJson) {
  LatencyHistogram h;
  h.record(12'000);
  h.record(2'500'000);
  const std::string json = h.to_json();
  EXPECT_NE(json.find("\"p99_ns\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"lower_ns\":12000"), std::string::npos) << json;
  EXPECT_NE(json.find("\"count\":2"), std::string::npos) << json;
  const std::string text = h.summary_text();
  EXPECT_NE(text.find("n=2"), std::string::npos) << text;
  EXPECT_NE(text.find("max=2500.0us"), std::string::npos) << text;
}
