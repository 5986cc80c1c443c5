// Bit layouts checked against hand-computed bytes (Intel and Motorola, DBC start-bit convention).
#include "spray/can/signal_codec.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "spray/can/dbc_parser.hpp"

namespace spray::can {
namespace {

DbcMessage message_with(DbcSignal s, uint8_t dlc = 8) {
  DbcMessage m;
  m.name = "M";
  m.id = 0x100;
  m.dlc = dlc;
  s.name = "S";
  m.signals.push_back(std::move(s));
  return m;
}

SignalRef ref(uint16_t start, uint16_t len, ByteOrder order, bool is_signed = false, double factor = 1.0,
              double offset = 0.0, double min = 0.0, double max = 0.0, ValueType type = ValueType::Integer) {
  DbcSignal s;
  s.start_bit = start;
  s.length = len;
  s.byte_order = order;
  s.is_signed = is_signed;
  s.factor = factor;
  s.offset = offset;
  s.minimum = min;
  s.maximum = max;
  s.value_type = type;
  return resolve_signal(message_with(s), "S");
}

CanFrame frame8() {
  CanFrame f;
  f.dlc = 8;
  return f;
}

using Bytes = std::array<uint8_t, 8>;

TEST(SignalCodec, IntelSixteenBitsAtZeroIsLittleEndian) {
  auto s = ref(0, 16, ByteOrder::Intel);
  CanFrame f = frame8();
  ASSERT_EQ(encode(s, 0x1234, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0x34, 0x12, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(decode(s, f).value, 0x1234);
}

TEST(SignalCodec, IntelTwelveBitsAtFourSpansTwoBytes) {
  auto s = ref(4, 12, ByteOrder::Intel);
  CanFrame f = frame8();
  ASSERT_EQ(encode_bits(s, 0xABC, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0xC0, 0xAB, 0, 0, 0, 0, 0, 0}));
}

TEST(SignalCodec, MotorolaStartBitSevenIsBigEndianFromByteZero) {
  auto s = ref(7, 16, ByteOrder::Motorola);
  CanFrame f = frame8();
  ASSERT_EQ(encode(s, 0x1234, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0x12, 0x34, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(decode(s, f).bits, 0x1234U);
}

TEST(SignalCodec, MotorolaStartBitIsTheMsbInSawtoothNumbering) {
  // 3|12@0: MSB at byte 0 bit 3, then bits 2..0, then all of byte 1.
  auto s = ref(3, 12, ByteOrder::Motorola);
  CanFrame f = frame8();
  ASSERT_EQ(encode_bits(s, 0xABC, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0x0A, 0xBC, 0, 0, 0, 0, 0, 0}));
  // 7|12@0: the whole of byte 0 then the high nibble of byte 1.
  auto t = ref(7, 12, ByteOrder::Motorola);
  CanFrame g = frame8();
  ASSERT_EQ(encode_bits(t, 0xABC, g), CodecStatus::Ok);
  EXPECT_EQ(g.data, (Bytes{0xAB, 0xC0, 0, 0, 0, 0, 0, 0}));
}

TEST(SignalCodec, MotorolaFieldInLaterBytes) {
  // 39|16@0: bytes 4 and 5 big endian.
  auto s = ref(39, 16, ByteOrder::Motorola);
  CanFrame f = frame8();
  f.data = {0, 0, 0, 0, 0xBE, 0xEF, 0, 0};
  EXPECT_EQ(decode(s, f).bits, 0xBEEFU);
  // 0|2@0: byte 0 bit 0 is the MSB, byte 1 bit 7 the LSB.
  auto t = ref(0, 2, ByteOrder::Motorola);
  CanFrame g = frame8();
  ASSERT_EQ(encode_bits(t, 0b11, g), CodecStatus::Ok);
  EXPECT_EQ(g.data, (Bytes{0x01, 0x80, 0, 0, 0, 0, 0, 0}));
}

TEST(SignalCodec, SignedValuesAreSignExtendedInBothOrders) {
  auto intel = ref(0, 8, ByteOrder::Intel, true);
  CanFrame f = frame8();
  f.data[0] = 0x80;
  EXPECT_EQ(decode(intel, f).value, -128.0);
  ASSERT_EQ(encode(intel, -1.0, f), CodecStatus::Ok);
  EXPECT_EQ(f.data[0], 0xFF);

  // 1|10@0-: byte 0 bits 1..0 then byte 1; -2 = 0x3FE.
  auto moto = ref(1, 10, ByteOrder::Motorola, true);
  CanFrame g = frame8();
  ASSERT_EQ(encode(moto, -2.0, g), CodecStatus::Ok);
  EXPECT_EQ(g.data, (Bytes{0x03, 0xFE, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(decode(moto, g).value, -2.0);
  EXPECT_EQ(bits_to_integer(moto, 0x3FE), -2);
}

TEST(SignalCodec, Float32AndFloat64) {
  auto f32 = ref(0, 32, ByteOrder::Intel, true, 1, 0, 0, 0, ValueType::Float32);
  CanFrame f = frame8();
  ASSERT_EQ(encode(f32, 1.5, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0x00, 0x00, 0xC0, 0x3F, 0, 0, 0, 0}));  // 0x3FC00000
  EXPECT_EQ(decode(f32, f).value, 1.5);

  auto f32m = ref(7, 32, ByteOrder::Motorola, false, 1, 0, 0, 0, ValueType::Float32);
  CanFrame g = frame8();
  ASSERT_EQ(encode(f32m, 1.5, g), CodecStatus::Ok);
  EXPECT_EQ(g.data, (Bytes{0x3F, 0xC0, 0x00, 0x00, 0, 0, 0, 0}));

  auto f64 = ref(0, 64, ByteOrder::Intel, false, 1, 0, 0, 0, ValueType::Float64);
  CanFrame h = frame8();
  ASSERT_EQ(encode(f64, 1.0, h), CodecStatus::Ok);
  EXPECT_EQ(h.data, (Bytes{0, 0, 0, 0, 0, 0, 0xF0, 0x3F}));
  EXPECT_EQ(decode(f64, h).value, 1.0);
}

TEST(SignalCodec, NanOrInfiniteFloatDecodesAsNotFinite) {
  auto f32 = ref(0, 32, ByteOrder::Intel, true, 1, 0, 0, 0, ValueType::Float32);
  CanFrame f = frame8();
  f.data = {0x00, 0x00, 0xC0, 0x7F, 0, 0, 0, 0};  // quiet NaN
  EXPECT_EQ(decode(f32, f).status, CodecStatus::NotFinite);
  f.data = {0x00, 0x00, 0x80, 0xFF, 0, 0, 0, 0};  // -Inf
  EXPECT_EQ(decode(f32, f).status, CodecStatus::NotFinite);
}

TEST(SignalCodec, FactorOffsetAndRoundingHalfAwayFromZero) {
  auto s = ref(0, 8, ByteOrder::Intel, false, 0.5, -40.0);
  CanFrame f = frame8();
  ASSERT_EQ(encode(s, 20.0, f), CodecStatus::Ok);
  EXPECT_EQ(f.data[0], 120);  // (20 + 40) / 0.5
  EXPECT_EQ(decode(s, f).value, 20.0);

  auto h = ref(0, 8, ByteOrder::Intel, true, 0.5);
  ASSERT_EQ(encode(h, 0.75, f), CodecStatus::Ok);  // 1.5 -> 2
  EXPECT_EQ(f.data[0], 2);
  ASSERT_EQ(encode(h, -0.75, f), CodecStatus::Ok);  // -1.5 -> -2
  EXPECT_EQ(f.data[0], 0xFE);
  ASSERT_EQ(encode(h, 0.7, f), CodecStatus::Ok);  // 1.4 -> 1
  EXPECT_EQ(f.data[0], 1);
}

TEST(SignalCodec, ClampsToPhysicalRangeAndReportsIt) {
  auto s = ref(0, 8, ByteOrder::Intel, false, 1, 0, 0, 100);
  CanFrame f = frame8();
  EXPECT_EQ(encode(s, 150, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0], 100);
  EXPECT_EQ(encode(s, -3, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0], 0);
  EXPECT_EQ(encode(s, 99, f), CodecStatus::Ok);
}

TEST(SignalCodec, ClampsToRawRangeWithoutPhysicalRange) {
  auto u = ref(0, 8, ByteOrder::Intel);  // [0|0]: no physical range
  CanFrame f = frame8();
  EXPECT_EQ(encode(u, 300, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0], 255);
  EXPECT_EQ(encode(u, -5, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[0], 0);
  auto i = ref(8, 8, ByteOrder::Intel, true);
  EXPECT_EQ(encode(i, 200, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[1], 0x7F);
  EXPECT_EQ(encode(i, -200, f), CodecStatus::Clamped);
  EXPECT_EQ(f.data[1], 0x80);
  EXPECT_EQ(f.data[0], 0) << "neighbouring field untouched";
}

TEST(SignalCodec, SixtyFourBitFields) {
  auto s = ref(0, 64, ByteOrder::Intel);
  CanFrame f = frame8();
  ASSERT_EQ(encode_bits(s, ~uint64_t{0}, f), CodecStatus::Ok);
  EXPECT_EQ(f.data, (Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
  auto m = ref(7, 64, ByteOrder::Motorola);
  f.data = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(decode(m, f).bits, 0x0102030405060708ULL);
  auto i = ref(0, 64, ByteOrder::Intel, true);
  EXPECT_EQ(encode(i, 1e30, f), CodecStatus::Clamped);
  EXPECT_EQ(decode(i, f).bits, 0x7FFFFFFFFFFFFFFFULL);
}

TEST(SignalCodec, NonFiniteEncodeLeavesTheFrameUntouched) {
  auto s = ref(0, 16, ByteOrder::Intel);
  CanFrame f = frame8();
  f.data = {9, 9, 9, 9, 9, 9, 9, 9};
  EXPECT_EQ(encode(s, std::numeric_limits<double>::quiet_NaN(), f), CodecStatus::NotFinite);
  EXPECT_EQ(encode(s, std::numeric_limits<double>::infinity(), f), CodecStatus::NotFinite);
  EXPECT_EQ(f.data, (Bytes{9, 9, 9, 9, 9, 9, 9, 9}));
}

TEST(SignalCodec, ShortFrameIsReportedNotRead) {
  auto s = ref(8, 16, ByteOrder::Intel);
  CanFrame f = frame8();
  f.dlc = 2;
  EXPECT_EQ(decode(s, f).status, CodecStatus::ShortFrame);
  EXPECT_EQ(encode(s, 1, f), CodecStatus::ShortFrame);
  EXPECT_EQ(decode(SignalRef{}, f).status, CodecStatus::ShortFrame) << "unresolved ref";
}

TEST(SignalCodec, MultiplexedSignalsWriteAndCheckTheMultiplexor) {
  const auto db = parse_dbc(
      "BO_ 256 Mux: 8 X\n"
      " SG_ Sel M : 0|8@1+ (1,0) [0|0] \"\" X\n"
      " SG_ A m1 : 8|16@1+ (1,0) [0|0] \"\" X\n"
      " SG_ B m2 : 8|16@1+ (1,0) [0|0] \"\" X\n",
      "mux.dbc");
  auto a = resolve_signal(db, "Mux", "A");
  auto b = resolve_signal(db, "Mux", "B");
  CanFrame f = resolve_message(db, "Mux").make_frame();
  ASSERT_EQ(encode(a, 0x1234, f), CodecStatus::Ok);
  EXPECT_EQ(f.data[0], 1);
  EXPECT_EQ(decode(a, f).value, 0x1234);
  EXPECT_EQ(decode(b, f).status, CodecStatus::MuxMismatch);
}

TEST(SignalCodec, ResolveNamesTheMissingPiece) {
  const auto db = parse_dbc("BO_ 256 Msg: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\nBO_ 257 Big: 12 X\n", "t.dbc");
  try {
    resolve_signal(db, "Msg", "Nope");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Nope"), std::string::npos);
  }
  EXPECT_THROW(resolve_signal(db, "Nope", "A"), std::invalid_argument);
  EXPECT_THROW(resolve_message(db, "Big"), std::invalid_argument) << "CAN FD length";
  EXPECT_THROW(make_bit_field(60, 8, ByteOrder::Intel), std::invalid_argument);
  // 56|2: fits in Intel order (bits 56-57) but not in Motorola (MSB is the last bit of byte 7).
  EXPECT_NO_THROW(make_bit_field(56, 2, ByteOrder::Intel));
  EXPECT_THROW(make_bit_field(56, 2, ByteOrder::Motorola), std::invalid_argument);
}

}  // namespace
}  // namespace spray::can
