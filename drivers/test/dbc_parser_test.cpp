#include "spray/can/dbc_parser.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "rig_dbc_test_support.hpp"

namespace spray::can {
namespace {

constexpr const char* kFull = R"(VERSION "1.0"

NS_ :
	NS_DESC_
	CM_
	BA_DEF_
	BA_
	VAL_
	SIG_VALTYPE_

BS_:

BU_: Ecu Tester

VAL_TABLE_ OnOff 1 "On" 0 "Off" ;

BO_ 100 Intel: 8 Ecu
 SG_ Speed : 0|16@1+ (0.01,0) [0|655.35] "km/h" Tester,Ecu
 SG_ Temp : 16|8@1- (0.5,-40) [-50|80] "degC" Tester
 SG_ Ratio : 32|32@1- (1,0) [0|0] "" Tester

BO_ 2566856832 Extended: 8 Ecu
 SG_ Word : 7|16@0+ (1,0) [0|65535] "" Vector__XXX

BO_ 200 Muxed: 8 Ecu
 SG_ Selector M : 0|8@1+ (1,0) [0|255] "" Tester
 SG_ A m0 : 8|16@1+ (1,0) [0|0] "" Tester
 SG_ B m1 : 8|16@1- (1,0) [0|0] "" Tester

BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX
 SG_ Orphan : 0|8@1+ (1,0) [0|0] "" Vector__XXX

BO_TX_BU_ 100 : Ecu,Tester;

CM_ "A network comment; with a semicolon";
CM_ BU_ Ecu "The ECU";
CM_ BO_ 100 "Intel message
spanning two lines";
CM_ SG_ 100 Speed "Vehicle \"speed\"";
CM_ BO_ 999 "comment on an unknown message is dropped";
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_ SG_ "GenSigStartValue" INT 0 100000;
BA_DEF_ "BusType" STRING ;
BA_DEF_DEF_ "GenMsgCycleTime" 50;
BA_DEF_DEF_ "BusType" "CAN";
BA_ "BusType" "CAN";
BA_ "GenMsgCycleTime" BO_ 100 10;
BA_ "GenSigStartValue" SG_ 100 Speed 0;
VAL_ 100 Temp -1 "Invalid" 0 "Zero" ;
VAL_ 200 Selector 0 "First" 1 "Second" ;
SIG_VALTYPE_ 100 Ratio : 1;
SIG_GROUP_ 100 Grp 1 : Speed Temp;
)";

TEST(DbcParser, ParsesEveryConstruct) {
  const DbcDatabase db = parse_dbc(kFull, "full.dbc");
  EXPECT_EQ(db.version, "1.0");
  EXPECT_EQ(db.nodes, (std::vector<std::string>{"Ecu", "Tester"}));
  ASSERT_EQ(db.messages.size(), 3U) << "the independent-signals pseudo message is dropped";

  const DbcMessage* intel = db.find_message("Intel");
  ASSERT_NE(intel, nullptr);
  EXPECT_EQ(intel->id, 100U);
  EXPECT_FALSE(intel->extended);
  EXPECT_EQ(intel->dlc, 8);
  EXPECT_EQ(intel->transmitter, "Ecu");
  EXPECT_EQ(intel->comment, "Intel message\nspanning two lines");
  EXPECT_EQ(intel->cycle_time_ms, 10);
  const DbcSignal* speed = intel->find_signal("Speed");
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(speed->start_bit, 0);
  EXPECT_EQ(speed->length, 16);
  EXPECT_EQ(speed->byte_order, ByteOrder::Intel);
  EXPECT_FALSE(speed->is_signed);
  EXPECT_DOUBLE_EQ(speed->factor, 0.01);
  EXPECT_DOUBLE_EQ(speed->maximum, 655.35);
  EXPECT_EQ(speed->unit, "km/h");
  EXPECT_EQ(speed->receivers, (std::vector<std::string>{"Tester", "Ecu"}));
  EXPECT_EQ(speed->comment, "Vehicle \"speed\"");
  const DbcSignal* temp = intel->find_signal("Temp");
  ASSERT_NE(temp, nullptr);
  EXPECT_TRUE(temp->is_signed);
  EXPECT_DOUBLE_EQ(temp->offset, -40.0);
  EXPECT_DOUBLE_EQ(temp->minimum, -50.0);
  ASSERT_NE(temp->value_text(-1), nullptr);
  EXPECT_EQ(*temp->value_text(-1), "Invalid");
  EXPECT_EQ(intel->find_signal("Ratio")->value_type, ValueType::Float32);
  EXPECT_FALSE(intel->find_signal("Ratio")->has_range());

  const DbcMessage* ext = db.find_message(0x18FF2080U, true);
  ASSERT_NE(ext, nullptr);
  EXPECT_EQ(ext->name, "Extended");
  EXPECT_EQ(ext->dbc_id(), 2566856832U);
  EXPECT_EQ(ext->cycle_time_ms, 50) << "BA_DEF_DEF_ default";
  EXPECT_EQ(ext->find_signal("Word")->byte_order, ByteOrder::Motorola);
  EXPECT_EQ(db.find_message(0x18FF2080U, false), nullptr);

  const DbcMessage* mux = db.find_message("Muxed");
  ASSERT_NE(mux, nullptr);
  ASSERT_NE(mux->multiplexor(), nullptr);
  EXPECT_EQ(mux->multiplexor()->name, "Selector");
  EXPECT_EQ(mux->find_signal("A")->mux_role, MuxRole::Multiplexed);
  EXPECT_EQ(mux->find_signal("B")->mux_value, 1U);
}

TEST(DbcParser, DoubleValueTypeAndExponentNumbers) {
  const auto db = parse_dbc(
      "BO_ 1 M: 8 X\n SG_ D : 0|64@1- (1E-3,-1.5e+2) [-1e6|1e6] \"\" X\nSIG_VALTYPE_ 1 D : 2;\n", "d.dbc");
  const DbcSignal& d = db.messages.at(0).signals.at(0);
  EXPECT_EQ(d.value_type, ValueType::Float64);
  EXPECT_DOUBLE_EQ(d.factor, 1e-3);
  EXPECT_DOUBLE_EQ(d.offset, -150.0);
  EXPECT_DOUBLE_EQ(d.minimum, -1e6);
}

TEST(DbcParser, ToleratesCrlfAndEmptyInput) {
  EXPECT_NO_THROW(parse_dbc("", "empty.dbc"));
  const auto db = parse_dbc("VERSION \"\"\r\n\r\nBO_ 5 M: 1 X\r\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\r\n", "crlf.dbc");
  EXPECT_EQ(db.messages.at(0).signals.size(), 1U);
}

TEST(DbcParser, ParsesTheRigDbcFiles) {
  const char* root = std::getenv("SPRAY_SOURCE_DIR");
  ASSERT_NE(root, nullptr);
  const auto a = load_dbc_file(std::string(root) + "/config/rig-a.dbc");
  const auto b = load_dbc_file(std::string(root) + "/config/rig-b.dbc");
  for (const auto* db : {&a, &b}) {
    EXPECT_EQ(db->messages.size(), 12U);
    for (const auto& m : db->messages) EXPECT_TRUE(m.cycle_time_ms.has_value() && *m.cycle_time_ms > 0) << m.name;
    const auto* wheel = db->find_message(0x0CFE48F0U, true);
    ASSERT_NE(wheel, nullptr);
    EXPECT_EQ(wheel->name, "WheelBasedSpeedDist");
  }
  const auto* pa = a.find_message("PressureTransducerTPDO1")->find_signal("PressureValue");
  const auto* pb = b.find_message("PressureTransducerTPDO1")->find_signal("PressureValue");
  EXPECT_EQ(pa->value_type, ValueType::Float32);
  EXPECT_EQ(pb->value_type, ValueType::Integer);
  EXPECT_DOUBLE_EQ(pb->factor, 0.01);
}

// One test per error kind, each pinning the line the error names.
void expect_error(const std::string& text, int line, const std::string& fragment) {
  try {
    parse_dbc(text, "bad.dbc");
    ADD_FAILURE() << "no error for: " << text;
  } catch (const DbcError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), "bad.dbc");
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.dbc:" + std::to_string(line) + ": ", 0), 0U) << e.what();
  }
}

constexpr const char* kMsg = "BO_ 100 M: 2 X\n";

TEST(DbcParserErrors, UnexpectedCharacter) { expect_error("VERSION \"\"\n\nBO_ 1 M: 8 X #\n", 3, "unexpected character '#'"); }
TEST(DbcParserErrors, UnterminatedString) { expect_error("VERSION \"\"\nCM_ \"never closed;\n\n", 2, "unterminated string"); }
TEST(DbcParserErrors, NotAKeyword) { expect_error("VERSION \"\"\n42\n", 2, "expected a section keyword"); }
TEST(DbcParserErrors, MessageIdNotANumber) { expect_error("\nBO_ abc M: 8 X\n", 2, "expected a message id"); }
TEST(DbcParserErrors, StandardIdTooLarge) { expect_error("BO_ 2048 M: 8 X\n", 1, "neither an 11-bit id"); }
TEST(DbcParserErrors, MissingColonAfterMessageName) { expect_error("BO_ 1 M 8 X\n", 1, "expected ':' after the message name"); }
TEST(DbcParserErrors, DlcTooLarge) { expect_error("BO_ 1 M: 65 X\n", 1, "exceeds 64 bytes"); }
TEST(DbcParserErrors, DuplicateMessageId) { expect_error("BO_ 1 A: 8 X\nBO_ 1 B: 8 X\n", 2, "duplicate message id"); }
TEST(DbcParserErrors, DuplicateMessageName) { expect_error("BO_ 1 A: 8 X\nBO_ 2 A: 8 X\n", 2, "duplicate message name"); }
TEST(DbcParserErrors, SignalOutsideMessage) { expect_error("VERSION \"\"\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n", 2, "SG_ outside"); }
TEST(DbcParserErrors, BadByteOrder) { expect_error(std::string(kMsg) + " SG_ S : 0|8@2+ (1,0) [0|0] \"\" X\n", 2, "byte order 0 (Motorola) or 1"); }
TEST(DbcParserErrors, MissingSign) { expect_error(std::string(kMsg) + " SG_ S : 0|8@1 (1,0) [0|0] \"\" X\n", 2, "'+' (unsigned) or '-'"); }
TEST(DbcParserErrors, MissingFactor) { expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (,0) [0|0] \"\" X\n", 2, "expected the signal factor"); }
TEST(DbcParserErrors, MissingUnit) { expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] X\n", 2, "unit string"); }
TEST(DbcParserErrors, ZeroLength) { expect_error(std::string(kMsg) + " SG_ S : 0|0@1+ (1,0) [0|0] \"\" X\n", 2, "not within 1..64"); }
TEST(DbcParserErrors, ZeroFactor) { expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (0,0) [0|0] \"\" X\n", 2, "factor 0"); }
TEST(DbcParserErrors, IntelSignalBeyondDlc) { expect_error(std::string(kMsg) + " SG_ S : 8|9@1+ (1,0) [0|0] \"\" X\n", 2, "does not fit in the 2-byte message"); }
TEST(DbcParserErrors, MotorolaSignalBeyondDlcUsesTheMsbConvention) {
  // 0|10 fits in Intel order; in Motorola its MSB is byte 0's LSB, so it runs into byte 2.
  EXPECT_NO_THROW(parse_dbc(std::string(kMsg) + " SG_ S : 0|10@1+ (1,0) [0|0] \"\" X\n", "ok.dbc"));
  expect_error(std::string(kMsg) + " SG_ S : 0|10@0+ (1,0) [0|0] \"\" X\n", 2, "does not fit");
  EXPECT_NO_THROW(parse_dbc(std::string(kMsg) + " SG_ S : 0|9@0+ (1,0) [0|0] \"\" X\n", "ok.dbc"));
  EXPECT_NO_THROW(parse_dbc(std::string(kMsg) + " SG_ S : 7|16@0+ (1,0) [0|0] \"\" X\n", "ok.dbc"));
}
TEST(DbcParserErrors, DuplicateSignal) {
  expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ S : 8|8@1+ (1,0) [0|0] \"\" X\n", 3, "duplicate signal 'S'");
}
TEST(DbcParserErrors, SecondMultiplexor) {
  expect_error(std::string(kMsg) + " SG_ A M : 0|4@1+ (1,0) [0|0] \"\" X\n SG_ B M : 4|4@1+ (1,0) [0|0] \"\" X\n", 3, "second multiplexor");
}
TEST(DbcParserErrors, MultiplexedWithoutMultiplexor) {
  expect_error(std::string(kMsg) + " SG_ A m1 : 0|4@1+ (1,0) [0|0] \"\" X\n", 2, "has no multiplexor");
}
TEST(DbcParserErrors, ExtendedMultiplexingRejected) {
  expect_error(std::string(kMsg) + " SG_ A m1M : 0|4@1+ (1,0) [0|0] \"\" X\n", 2, "extended multiplexing");
}
TEST(DbcParserErrors, BadMultiplexerIndicator) {
  expect_error(std::string(kMsg) + " SG_ A x2 : 0|4@1+ (1,0) [0|0] \"\" X\n", 2, "multiplexer indicator");
}
TEST(DbcParserErrors, ValueTableForUnknownMessage) { expect_error(std::string(kMsg) + "VAL_ 7 S 1 \"a\" ;\n", 2, "unknown message id 7"); }
TEST(DbcParserErrors, ValueTableForUnknownSignal) {
  expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nVAL_ 100 T 1 \"a\" ;\n", 3, "unknown signal 'T'");
}
TEST(DbcParserErrors, ValueTableEntryWithoutText) {
  expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nVAL_ 100 S 1 2 ;\n", 3, "description string");
}
TEST(DbcParserErrors, FloatValueTypeOnWrongLength) {
  expect_error(std::string(kMsg) + " SG_ S : 0|16@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 100 S : 1;\n", 3, "needs a 32-bit signal");
}
TEST(DbcParserErrors, UnknownValueType) {
  expect_error("BO_ 100 M: 4 X\n SG_ S : 0|32@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 100 S : 3;\n", 3, "value type 0, 1");
}
TEST(DbcParserErrors, ValueTypeForUnknownSignal) {
  expect_error(std::string(kMsg) + "SIG_VALTYPE_ 100 Nope : 1;\n", 2, "unknown signal 'Nope'");
}
TEST(DbcParserErrors, CycleTimeForUnknownMessage) {
  expect_error(std::string(kMsg) + "BA_ \"GenMsgCycleTime\" BO_ 5 10;\n", 2, "unknown message id 5");
}
TEST(DbcParserErrors, CycleTimeNotANumber) {
  expect_error(std::string(kMsg) + "BA_ \"GenMsgCycleTime\" BO_ 100 \"fast\";\n", 2, "GenMsgCycleTime");
}
TEST(DbcParserErrors, CycleTimeDefaultOutOfRange) {
  expect_error(std::string(kMsg) + "BA_DEF_DEF_ \"GenMsgCycleTime\" 1e300;\n", 2, "GenMsgCycleTime default");
}
TEST(DbcParserErrors, ValueTableRawValueNotAnInteger) {
  expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nVAL_ 100 S 1e300 \"a\" ;\n", 3, "integer raw value");
  expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nVAL_ 100 S 1.5 \"a\" ;\n", 3, "integer raw value");
}
TEST(DbcParserErrors, StatementRunsIntoTheNextSection) {
  expect_error("VAL_TABLE_ T 1 \"a\"\n\nBO_ 1 M: 8 X\n", 3, "expected ';' to end the 'VAL_TABLE_' statement begun at line 1");
}
TEST(DbcParserErrors, StatementRunsIntoEndOfFile) { expect_error("\nCM_ \"x\"", 2, "expected ';'"); }
TEST(DbcParserErrors, EndOfFileInsideSignal) { expect_error(std::string(kMsg) + " SG_ S : 0|8@1+ (1,0)", 2, "got end of file"); }
TEST(DbcParserErrors, UnreadableFile) {
  try {
    load_dbc_file("/nonexistent/x.dbc");
    FAIL();
  } catch (const DbcError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.dbc"), std::string::npos);
  }
}

}  // namespace
}  // namespace spray::can

TEST(DbcReceiveFilters, EveryMessageAnotherNodeSendsAndNoneOfOurs) {
  const auto db = spray::can::test::load_rig_dbc("rig-a.dbc");
  const auto filters = spray::can::receive_filters(db, "SprayRigD");
  auto passes = [&](uint32_t id, bool ext) {
    return spray::can::passes_filters(filters, spray::can::CanFrame{id, ext, false, 0, {}, 0});
  };
  EXPECT_TRUE(passes(400, false));             // PressureTransducerTPDO1
  EXPECT_TRUE(passes(416, false));             // ValveStatus
  EXPECT_TRUE(passes(0x0CFE4822, true));       // wheel speed, any source address
  EXPECT_FALSE(passes(544, false));            // ValveCommand: our own
  EXPECT_FALSE(passes(560, false));            // SectionCommand: our own
  EXPECT_FALSE(passes(0x123, false));          // not in the DBC
  EXPECT_EQ(spray::can::receive_filters(db, "TractorECU").size() + 3, db.messages.size());
}
