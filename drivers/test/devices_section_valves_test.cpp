#include "spray/can/devices/section_valves.hpp"

#include <gtest/gtest.h>

#include "rig_dbc_test_support.hpp"

namespace spray::can {
namespace {

using test::at;
using test::frame;
using test::kMs;

class SectionValvesTest : public ::testing::Test {
 protected:
  DbcDatabase db = test::load_rig_dbc("rig-a.dbc");
  SectionValvesConfig config;
};

TEST_F(SectionValvesTest, CommandBitmaskLayoutAndClamp) {
  config.section_count = 6;
  SectionValves sv(db, config);
  CanFrame f;
  ASSERT_EQ(sv.encode_command(0b000101, 0, f), CodecStatus::Ok);
  EXPECT_EQ(f.id, 0x230U);
  ASSERT_EQ(f.dlc, 8);  // 64 bits: one per section, up to 64
  EXPECT_EQ(f.data[0], 0x05);
  EXPECT_EQ(f.data[1], 0x00);
  EXPECT_EQ(sv.encode_command(0x01FF, 0, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0], 0x3F);
  EXPECT_EQ(f.data[1], 0x00);
  EXPECT_EQ(sv.commanded(), 0x3F);
}

TEST_F(SectionValvesTest, MismatchTimeIsTracked) {
  config.section_count = 8;
  SectionValves sv(db, config);
  SectionValvesEmulator node(db, config);
  CanFrame cmd;
  CanFrame fb;
  sv.encode_command(0x0F, 0, cmd);
  EXPECT_FALSE(sv.mismatch_since_ns().has_value()) << "no feedback yet";
  node.encode_feedback(0x0F, fb);
  ASSERT_EQ(sv.on_frame(at(fb, 10 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(sv.feedback(), 0x0F);
  EXPECT_FALSE(sv.mismatch_since_ns().has_value());

  sv.encode_command(0x1F, 100 * kMs, cmd);  // section 5 on; feedback still 0x0F
  EXPECT_EQ(sv.mismatch_mask(), 0x10);
  EXPECT_EQ(sv.mismatch_since_ns(), 100 * kMs);
  ASSERT_EQ(sv.on_frame(at(fb, 120 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(sv.mismatch_since_ns(), 100 * kMs) << "still disagreeing: the start time is kept";
  EXPECT_EQ(sv.mismatch_duration_ns(350 * kMs), 250 * kMs);

  node.encode_feedback(0x1F, fb);
  ASSERT_EQ(sv.on_frame(at(fb, 400 * kMs)), DecodeResult::Accepted);
  EXPECT_FALSE(sv.mismatch_since_ns().has_value());
  EXPECT_EQ(sv.mismatch_duration_ns(500 * kMs), 0);

  node.encode_feedback(0x1E, fb);  // section 1 closes by itself
  ASSERT_EQ(sv.on_frame(at(fb, 600 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(sv.mismatch_mask(), 0x01);
  EXPECT_EQ(sv.mismatch_since_ns(), 600 * kMs);
}

TEST_F(SectionValvesTest, BadFeedbackFrames) {
  config.section_count = 4;
  SectionValves sv(db, config);
  SectionValvesEmulator node(db, config);
  CanFrame fb;
  node.encode_feedback(0x10, fb);  // a section that does not exist
  EXPECT_EQ(sv.on_frame(fb), DecodeResult::OutOfRange);
  EXPECT_FALSE(sv.feedback().has_value());
  EXPECT_EQ(sv.on_frame(frame(0x1B0, false, {0x01})), DecodeResult::WrongDlc);
  EXPECT_EQ(sv.on_frame(frame(0x1B0, false, {0x03, 0x00})), DecodeResult::WrongDlc) << "the DBC's frame has 8 bytes";
  EXPECT_EQ(sv.on_frame(frame(0x1B0, false, {0, 0, 0, 0, 0, 0, 0, 0x80})), DecodeResult::OutOfRange) << "section 64";
  EXPECT_EQ(sv.on_frame(frame(0x1B1, false, {0x01, 0x00})), DecodeResult::NotMine);
  EXPECT_EQ(sv.on_frame(frame(0x730, false, {0x05})), DecodeResult::Accepted) << "heartbeat";
  EXPECT_EQ(sv.heartbeat().state(), NmtState::Operational);
  EXPECT_TRUE(sv.is_stale(0));
  ASSERT_EQ(sv.on_frame(frame(0x1B0, false, {0x03, 0, 0, 0, 0, 0, 0, 0}, 1000 * kMs)), DecodeResult::Accepted);
  EXPECT_FALSE(sv.is_stale(1100 * kMs));
  EXPECT_TRUE(sv.is_stale(1101 * kMs));
}

TEST_F(SectionValvesTest, EmulatorDecodesCommands) {
  SectionValves sv(db, config);
  SectionValvesEmulator node(db, config);
  CanFrame cmd;
  sv.encode_command(0xA5C3, 0, cmd);
  ASSERT_EQ(node.on_frame(at(cmd, 5 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(node.latest_command(), 0xA5C3);
  EXPECT_EQ(node.command_age_ns(15 * kMs), 10 * kMs);
  EXPECT_EQ(node.on_frame(frame(0x230, false, {1, 2, 3})), DecodeResult::WrongDlc);
  EXPECT_EQ(node.encode_heartbeat(NmtState::Stopped).data[0], 0x04);
}

TEST_F(SectionValvesTest, SectionCountMustFit) {
  config.section_count = 0;
  EXPECT_THROW(SectionValves(db, config), std::invalid_argument);
  config.section_count = 65;
  EXPECT_THROW(SectionValves(db, config), std::invalid_argument);
  config.section_count = 64;
  EXPECT_NO_THROW(SectionValves(db, config));
}

TEST_F(SectionValvesTest, SixtyFourSections) {
  config.section_count = 64;
  SectionValves sv(db, config);
  SectionValvesEmulator node(db, config);
  EXPECT_EQ(sv.valid_mask(), ~SectionBits{0});
  CanFrame cmd;
  ASSERT_EQ(sv.encode_command(0x8000'0000'0000'0001u, 0, cmd), CodecStatus::Ok);
  EXPECT_EQ(cmd.data[0], 0x01);
  EXPECT_EQ(cmd.data[7], 0x80) << "section 64 is bit 63, the last byte's top bit (Intel order)";
  ASSERT_EQ(node.on_frame(at(cmd, kMs)), DecodeResult::Accepted);
  EXPECT_EQ(node.latest_command(), 0x8000'0000'0000'0001u);
  CanFrame fb;
  node.encode_feedback(0x0000'0000'0000'0001u, fb);  // section 64 stays closed
  ASSERT_EQ(sv.on_frame(at(fb, 20 * kMs)), DecodeResult::Accepted);
  EXPECT_EQ(sv.mismatch_mask(), 0x8000'0000'0000'0000u);
}

// A node whose DBC carries a 16-bit mask (2-byte PDO) takes at most 16 sections.
TEST_F(SectionValvesTest, ShorterMaskSignalBoundsTheCount) {
  const DbcDatabase small = parse_dbc(R"(VERSION ""
BU_: SprayRigD SectionNode
BO_ 560 SectionCommand: 2 SprayRigD
 SG_ SectionCommandMask : 0|16@1+ (1,0) [0|65535] "" SectionNode
BO_ 432 SectionFeedback: 2 SectionNode
 SG_ SectionFeedbackMask : 0|16@1+ (1,0) [0|65535] "" SprayRigD
BO_ 1840 SectionHeartbeat: 1 SectionNode
 SG_ NmtState : 0|8@1+ (1,0) [0|127] "" SprayRigD
)",
                                      "sixteen.dbc");
  config.section_count = 16;
  SectionValves sv(small, config);
  CanFrame cmd;
  EXPECT_EQ(sv.encode_command(0x1'FFFFu, 0, cmd), CodecStatus::Clamped);
  EXPECT_EQ(cmd.dlc, 2);
  EXPECT_EQ(sv.commanded(), 0xFFFFu);
  config.section_count = 17;
  try {
    SectionValves too_many(small, config);
    ADD_FAILURE() << "17 sections accepted on a 16-bit mask";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(16 and 16 bits), got 17"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace spray::can
