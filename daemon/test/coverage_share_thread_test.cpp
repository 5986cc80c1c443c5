// Two sprayers, one field: a coverage segment survives the trip local frame -> Coverage sample
// (projected CRS) -> local frame; a segment of more runs than a sample holds goes out in several;
// a sample of another CRS is refused; and two share threads on one DDS domain hand each other's
// segments to their co-simulations (and their own echo too, which PeerCoverage drops).
#include "spray/daemon/coverage_share_thread.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <utility>
#include <vector>

#include "../dds/test/dds_test_domain.hpp"

using namespace spray;
using namespace spray::daemon;

namespace {
field::CoverageSegment segment(const std::string& rig, int quads, double t = 12.5) {
  field::CoverageSegment s{rig, "job-7", t, false, {}};
  for (int k = 0; k < quads; ++k)
    s.quads.push_back({{1.0 * k, 0}, {1.0 * k, -24}, {1.0 * k + 0.5, 0}, {1.0 * k + 0.5, -24}});
  return s;
}
}  // namespace

TEST(CoverageConversion, RoundTripsThroughTheProjectedCrs) {
  const field::CoverageSegment s = segment("rig-a", 3);
  spray_rig_Coverage d;
  to_dds(s, 0, 640000.0, 5800000.0, 32631, 9, d);
  EXPECT_EQ(d.quad_count, 3);
  EXPECT_DOUBLE_EQ(d.quads[2].x[0], 640002.0);
  EXPECT_DOUBLE_EQ(d.quads[2].y[1], 5800000.0 - 24);
  EXPECT_EQ(d.t_ns, 12'500'000'000);
  field::CoverageSegment back;
  ASSERT_TRUE(from_dds(d, 640000.0, 5800000.0, 32631, back));
  EXPECT_EQ(back.rig_id, "rig-a");
  EXPECT_EQ(back.job_id, "job-7");
  ASSERT_EQ(back.quads.size(), 3u);
  EXPECT_DOUBLE_EQ(back.quads[2].r1.x, 2.5);
  EXPECT_FALSE(from_dds(d, 640000.0, 5800000.0, 32632, back));  // another field's frame
  // 20 runs: the first sample carries 16, the second the 4 left.
  const field::CoverageSegment big = segment("rig-a", 20);
  to_dds(big, 16, 0, 0, 32631, 10, d);
  EXPECT_EQ(d.quad_count, 4);
  EXPECT_DOUBLE_EQ(d.quads[0].x[0], 16.0);
}

TEST(CoverageShareThread, TwoRigsOnOneDomainReceiveEachOthersSegments) {
  const uint32_t domain = test::use_loopback_and_private_domain();
  CoverageShareThread a(std::make_unique<CoverageShare>(domain, ""), 0, 0, 32631);
  CoverageShareThread b(std::make_unique<CoverageShare>(domain, ""), 0, 0, 32631);
  a.start();
  b.start();
  field::PeerCoverage seen_by_b("rig-b", "job-7", 0.0);
  field::CoverageSegment s;
  bool got = false;
  std::vector<std::pair<double, std::size_t>> arrived;  // t, quads
  for (int i = 0; i < 400 && !got; ++i) {  // discovery, then reliable delivery: at most a few s
    a.out().enqueue(segment("rig-a", 20, 1.0 + i));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    while (b.in().try_dequeue(s)) {
      arrived.push_back({s.t_s, s.quads.size()});
      got = seen_by_b.accept(std::move(s)) || got;
    }
  }
  ASSERT_TRUE(got) << "rig-b never saw rig-a's coverage";
  // 20 runs go out as 16 + 4, in order; the first is 1 us short of t, so a peer in lockstep
  // waits for the second before it takes rig-a's coverage as complete up to t.
  ASSERT_GE(arrived.size(), 2u);
  ASSERT_EQ(arrived[0].second, 16u);
  EXPECT_EQ(arrived[1].second, 4u);
  EXPECT_NEAR(arrived[1].first - arrived[0].first, 1e-6, 1e-9);
  EXPECT_EQ(seen_by_b.peers(), 1u);
  a.finish("rig-a", "job-7", 99.0);
  for (int i = 0; i < 300 && !std::isinf(seen_by_b.slowest_peer_s()); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    while (b.in().try_dequeue(s)) seen_by_b.accept(std::move(s));
  }
  EXPECT_TRUE(std::isinf(seen_by_b.slowest_peer_s()));  // rig-a said it has finished
  EXPECT_GT(a.published(), 1u);
  b.stop();
}
