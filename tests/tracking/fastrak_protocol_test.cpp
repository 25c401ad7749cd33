// Record codecs against records built byte for byte from the manual's format, resynchronization after
// garbage, the command scanner and the status record.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/errors.h"
#include "tracking/fastrak_protocol.h"

namespace scanpaint::tracking::fastrak {
namespace {

std::string bytes(std::initializer_list<int> values) {
  std::string out;
  for (int v : values) out += static_cast<char>(v);
  return out;
}

// The default output list (2, 4, 1): "01 " then six 7-character values at offsets 3, 10, 17, 24, 31, 38.
const std::string kDefaultAscii =
    std::string("01 ") + "  12.34" + "-  5.67" + "   0.50" + "  90.00" + "- 45.50" + " 179.99" + "\r\n";

TEST(FastrakRecord, DefaultAsciiRecordIs47BytesAndDecodes) {
  ASSERT_EQ(kDefaultAscii.size(), 47u);
  EXPECT_EQ(record_bytes(default_output_list(), Format::ascii), 47u);
  const auto r = decode_record(kDefaultAscii, default_output_list(), Format::ascii);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->station, 1);
  EXPECT_EQ(r->error_code, ' ');
  EXPECT_EQ(*r->position, Eigen::Vector3d(12.34, -5.67, 0.5));
  EXPECT_EQ(*r->euler_deg, Eigen::Vector3d(90.0, -45.5, 179.99));
  EXPECT_FALSE(r->quaternion);
  EXPECT_FALSE(r->stylus_pressed);
}

TEST(FastrakRecord, EncodesTheDefaultAsciiRecordByteForByte) {
  Record r;
  r.position = Eigen::Vector3d(12.34, -5.67, 0.5);
  r.euler_deg = Eigen::Vector3d(90.0, -45.5, 179.99);
  std::string out;
  encode_record(r, default_output_list(), Format::ascii, out);
  EXPECT_EQ(out, kDefaultAscii);
}

TEST(FastrakRecord, AsciiAcceptsTheSignNextToTheDigitsAndErrorLetters) {
  std::string record = std::string("03B") + "  12.34" + "  -5.67" + "   0.50" + "  90.00" + " -45.50" + " 179.99" + "\r\n";
  const auto r = decode_record(record, default_output_list(), Format::ascii);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->station, 3);
  EXPECT_EQ(r->error_code, 'B');
  EXPECT_EQ(r->position->y(), -5.67);
  EXPECT_EQ(r->euler_deg->y(), -45.5);
}

TEST(FastrakRecord, RejectsMalformedAsciiRecords) {
  auto broken = [](std::size_t at, char c) {
    std::string s = kDefaultAscii;
    s[at] = c;
    return decode_record(s, default_output_list(), Format::ascii).has_value();
  };
  EXPECT_TRUE(broken(5, ' '));    // a blank digit still leaves a number ("   2.34")
  EXPECT_FALSE(broken(6, 'x'));   // not a digit
  EXPECT_FALSE(broken(45, 'X'));  // no CR
  EXPECT_FALSE(broken(0, '1'));   // not a data record
  EXPECT_FALSE(broken(1, '7'));   // no such station
  EXPECT_FALSE(broken(2, '#'));   // neither blank nor letter
  EXPECT_FALSE(broken(25, '9'));  // azimuth 990.00 is not an angle
  EXPECT_FALSE(decode_record(kDefaultAscii.substr(0, 46), default_output_list(), Format::ascii));
}

TEST(FastrakRecord, QuaternionAndStylusAsciiRecord) {
  const std::vector<int> list{2, 11, 16, 1};
  const std::string expected = std::string("01 ") + "   1.00" + "-  2.50" + "  30.25" + " 0.5000" + "-0.5000" +
                               " 0.5000" + "-0.5000" + " 1" + "\r\n";
  ASSERT_EQ(expected.size(), record_bytes(list, Format::ascii));
  Record r;
  r.position = Eigen::Vector3d(1.0, -2.5, 30.25);
  r.quaternion = Eigen::Vector4d(0.5, -0.5, 0.5, -0.5);
  r.stylus_pressed = true;
  std::string out;
  encode_record(r, list, Format::ascii, out);
  EXPECT_EQ(out, expected);
  const auto back = decode_record(expected, list, Format::ascii);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back->quaternion, Eigen::Vector4d(0.5, -0.5, 0.5, -0.5));
  EXPECT_TRUE(*back->stylus_pressed);
}

TEST(FastrakRecord, BinaryRecordByteForByte) {
  const std::vector<int> list{2, 11, 16, 1};
  // 1.0f = 3F800000, -2.5f = C0200000, 0.5f = 3F000000, -0.5f = BF000000, little-endian.
  const std::string expected = std::string("02 ") + bytes({0x00, 0x00, 0x80, 0x3F}) + bytes({0x00, 0x00, 0x20, 0xC0}) +
                               bytes({0x00, 0x00, 0x00, 0x3F}) + bytes({0x00, 0x00, 0x00, 0x3F}) +
                               bytes({0x00, 0x00, 0x00, 0xBF}) + bytes({0x00, 0x00, 0x00, 0x3F}) +
                               bytes({0x00, 0x00, 0x00, 0xBF}) + " 0" + "\r\n";
  ASSERT_EQ(expected.size(), 35u);
  EXPECT_EQ(record_bytes(list, Format::binary), 35u);
  Record r;
  r.station = 2;
  r.position = Eigen::Vector3d(1.0, -2.5, 0.5);
  r.quaternion = Eigen::Vector4d(0.5, -0.5, 0.5, -0.5);
  r.stylus_pressed = false;
  std::string out;
  encode_record(r, list, Format::binary, out);
  EXPECT_EQ(out, expected);
  const auto back = decode_record(expected, list, Format::binary);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->station, 2);
  EXPECT_EQ(*back->position, Eigen::Vector3d(1.0, -2.5, 0.5));
  EXPECT_FALSE(*back->stylus_pressed);
}

TEST(FastrakRecord, BinaryDefaultListAndSpaceItem) {
  const std::vector<int> list{2, 0, 4, 1};
  // 10.0f = 41200000, 90.0f = 42B40000, -45.0f = C2340000, 0 = 00000000.
  const std::string expected = std::string("01E") + bytes({0x00, 0x00, 0x20, 0x41}) + bytes({0, 0, 0, 0}) +
                               bytes({0x00, 0x00, 0x20, 0x41}) + " " + bytes({0x00, 0x00, 0xB4, 0x42}) +
                               bytes({0x00, 0x00, 0x34, 0xC2}) + bytes({0, 0, 0, 0}) + "\r\n";
  ASSERT_EQ(expected.size(), record_bytes(list, Format::binary));
  const auto r = decode_record(expected, list, Format::binary);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->error_code, 'E');
  EXPECT_EQ(*r->position, Eigen::Vector3d(10, 0, 10));
  EXPECT_EQ(*r->euler_deg, Eigen::Vector3d(90, -45, 0));
  std::string bad = expected;
  bad[15] = 'x';  // the space item
  EXPECT_FALSE(decode_record(bad, list, Format::binary));
}

TEST(FastrakRecord, BinaryRejectsImplausibleValues) {
  const std::vector<int> list{2, 11, 1};
  Record r;
  r.position = Eigen::Vector3d(1, 2, 3);
  r.quaternion = Eigen::Vector4d(1, 0, 0, 0);
  std::string ok;
  encode_record(r, list, Format::binary, ok);
  ASSERT_TRUE(decode_record(ok, list, Format::binary));
  std::string nan_record = ok;
  nan_record.replace(3, 4, bytes({0x00, 0x00, 0xC0, 0x7F}));  // quiet NaN
  EXPECT_FALSE(decode_record(nan_record, list, Format::binary));
  std::string not_unit = ok;
  not_unit.replace(15, 4, bytes({0x00, 0x00, 0x00, 0x40}));  // w = 2
  EXPECT_FALSE(decode_record(not_unit, list, Format::binary));
}

TEST(FastrakRecord, EncoderRefusesWhatItCannotSend) {
  Record r;
  r.position = Eigen::Vector3d(1000.0, 0, 0);
  r.euler_deg = Eigen::Vector3d::Zero();
  std::string out;
  EXPECT_THROW(encode_record(r, default_output_list(), Format::ascii, out), InvalidInput);
  EXPECT_TRUE(out.empty());
  r.position = Eigen::Vector3d::Zero();
  EXPECT_THROW(encode_record(r, std::vector<int>{2, 11, 1}, Format::ascii, out), InvalidInput);  // no quaternion
  EXPECT_THROW(encode_record(r, std::vector<int>{2, 4}, Format::ascii, out), InvalidInput);      // no CR LF
  EXPECT_TRUE(out.empty());
}

TEST(FastrakOutputList, Validation) {
  EXPECT_NO_THROW(validate_output_list(std::vector<int>{2, 4, 1}));
  EXPECT_NO_THROW(validate_output_list(std::vector<int>{2, 0, 11, 0, 16, 1}));
  EXPECT_THROW(validate_output_list(std::vector<int>{}), InvalidInput);
  EXPECT_THROW(validate_output_list(std::vector<int>{2, 52, 1}), InvalidInput);
  EXPECT_THROW(validate_output_list(std::vector<int>{2, 2, 1}), InvalidInput);
  EXPECT_THROW(validate_output_list(std::vector<int>{2, 4}), InvalidInput);
}

Eigen::Matrix3d rz(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}
Eigen::Matrix3d ry(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return m;
}
Eigen::Matrix3d rx(double a) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}

TEST(FastrakOrientation, EulerIsRzRyRxAndRoundTrips) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> az(-180, 180), el(-89, 89);
  const double d = std::numbers::pi / 180;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d aer(az(rng), el(rng), az(rng));
    const Eigen::Matrix3d expected = rz(aer[0] * d) * ry(aer[1] * d) * rx(aer[2] * d);
    const Eigen::Quaterniond q = quaternion_from_euler_deg(aer);
    EXPECT_LT((q.toRotationMatrix() - expected).norm(), 1e-12);
    EXPECT_LT((euler_deg_from_quaternion(q) - aer).norm(), 1e-9);
  }
  // Azimuth 90 turns the stylus (+X) to +Y; elevation 90 turns it to -Z.
  EXPECT_TRUE((quaternion_from_euler_deg({90, 0, 0}) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((quaternion_from_euler_deg({0, 90, 0}) * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitZ()));
}

TEST(FastrakOrientation, EveryRepresentationGivesTheSameRotation) {
  const Eigen::Quaterniond q = quaternion_from_euler_deg({33, -21, 140});
  Record full;
  set_record_orientation(full, q);
  Record only_euler, only_cosines, only_quaternion;
  only_euler.euler_deg = full.euler_deg;
  only_cosines.x_cosines = full.x_cosines;
  only_cosines.y_cosines = full.y_cosines;
  only_quaternion.quaternion = full.quaternion;
  for (const Record* r : {&only_euler, &only_cosines, &only_quaternion}) {
    const auto back = record_orientation(*r);
    ASSERT_TRUE(back);
    EXPECT_LT(back->angularDistance(q), 1e-9);
  }
  // The x direction cosines are the stylus direction.
  EXPECT_TRUE(full.x_cosines->isApprox(q * Eigen::Vector3d::UnitX()));
  EXPECT_FALSE(record_orientation(Record{}));
}

std::vector<Record> random_records(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> p(-40, 40);
  std::vector<Record> out;
  for (std::size_t i = 0; i < n; ++i) {
    Record r;
    r.station = 1 + static_cast<int>(i % 2);
    r.error_code = i % 17 == 5 ? 'C' : ' ';
    r.position = Eigen::Vector3d(p(rng), p(rng), p(rng));
    set_record_orientation(r, Eigen::Quaterniond(p(rng), p(rng), p(rng), p(rng)).normalized());
    r.stylus_pressed = i % 3 == 0;
    out.push_back(r);
  }
  return out;
}

void expect_records_match(const Record& a, const Record& b, double tolerance) {
  EXPECT_EQ(a.station, b.station);
  EXPECT_EQ(a.error_code, b.error_code);
  EXPECT_LT((*a.position - *b.position).norm(), tolerance);
  EXPECT_LT((*a.quaternion - *b.quaternion).norm(), tolerance);
  EXPECT_EQ(*a.stylus_pressed, *b.stylus_pressed);
}

class RecordParserTest : public ::testing::TestWithParam<Format> {};

TEST_P(RecordParserTest, ByteAtATimeGivesEveryRecord) {
  const Format format = GetParam();
  const std::vector<int> list = driver_output_list();
  const auto records = random_records(300, 1);
  std::string stream;
  for (const auto& r : records) encode_record(r, list, format, stream);
  RecordParser parser(format);
  parser.set_output_list(1, list);
  parser.set_output_list(2, list);
  std::vector<Record> out;
  for (char c : stream) parser.feed(std::string_view(&c, 1), out);
  ASSERT_EQ(out.size(), records.size());
  for (std::size_t i = 0; i < out.size(); ++i) expect_records_match(out[i], records[i], 1e-2);
  EXPECT_EQ(parser.counters().bytes_discarded, 0u);
  EXPECT_EQ(parser.counters().resyncs, 0u);
}

TEST_P(RecordParserTest, ResynchronizesAfterGarbagePartialRecordsAndStatusRecords) {
  const Format format = GetParam();
  const std::vector<int> list = driver_output_list();
  const auto records = random_records(400, 2);
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> byte(0, 255), coin(0, 5), length(1, 30);
  std::string stream;
  std::size_t garbage_bytes = 0, garbage_runs = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (i > 0 && coin(rng) == 0) {
      std::string junk;
      switch (coin(rng) % 3) {
        case 0:  // random bytes
          for (int k = length(rng); k > 0; --k) junk += static_cast<char>(byte(rng));
          break;
        case 1: {  // a record cut short, as when the device drops the rest
          std::string whole;
          encode_record(records[(i * 7) % records.size()], list, format, whole);
          junk = whole.substr(0, 1 + static_cast<std::size_t>(length(rng)) % (whole.size() - 1));
          break;
        }
        default:  // a status record, and a false start that looks like a header
          junk = encode_status_record(StatusRecord{}) + "01 " + "\r\n";
          break;
      }
      stream += junk;
      garbage_bytes += junk.size();
      ++garbage_runs;
    }
    encode_record(records[i], list, format, stream);
  }
  RecordParser parser(format);
  parser.set_output_list(1, list);
  parser.set_output_list(2, list);
  std::vector<Record> out;
  // Fed in uneven chunks, as reads from a port arrive.
  for (std::size_t pos = 0; pos < stream.size();) {
    const std::size_t n = std::min<std::size_t>(stream.size() - pos, 1 + static_cast<std::size_t>(byte(rng)) % 90);
    parser.feed(std::string_view(stream).substr(pos, n), out);
    pos += n;
  }
  ASSERT_EQ(out.size(), records.size());
  for (std::size_t i = 0; i < out.size(); ++i) expect_records_match(out[i], records[i], 1e-2);
  EXPECT_EQ(parser.counters().bytes_discarded, garbage_bytes);
  EXPECT_EQ(parser.counters().resyncs, garbage_runs);
  EXPECT_GT(garbage_runs, 30u);
}

INSTANTIATE_TEST_SUITE_P(Formats, RecordParserTest, ::testing::Values(Format::ascii, Format::binary));

TEST(RecordParser, IgnoresStationsWithoutAnOutputList) {
  RecordParser parser(Format::ascii);
  parser.set_output_list(1, default_output_list());
  std::string stream = kDefaultAscii;
  stream[1] = '3';
  stream += kDefaultAscii;
  std::vector<Record> out;
  parser.feed(stream, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].station, 1);
  EXPECT_EQ(parser.counters().bytes_discarded, 47u);
  EXPECT_THROW(parser.set_output_list(5, default_output_list()), InvalidInput);
}

TEST(FastrakStatus, RoundTripsAndIsFoundInNoise) {
  StatusRecord s;
  s.station = 2;
  s.flags = 0x9;
  s.version = "3.0";
  s.identification = "test unit";
  const std::string text = encode_status_record(s);
  EXPECT_EQ(text.size(), kStatusRecordBytes);
  EXPECT_EQ(text.substr(0, 6), "22S009");
  std::size_t end = 0;
  const auto back = find_status_record("garbage 0\r\n" + text + "01 ", &end);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->station, 2);
  EXPECT_TRUE(back->binary());
  EXPECT_TRUE(back->continuous());
  EXPECT_FALSE(back->centimetres());
  EXPECT_EQ(back->version, "3.0");
  EXPECT_EQ(back->identification, "test unit");
  EXPECT_EQ(end, 11 + kStatusRecordBytes);
  EXPECT_FALSE(find_status_record(text.substr(0, 40)));
}

TEST(FastrakCommands, ScannerSplitsImmediateAndParameterCommands) {
  CommandScanner scanner;
  std::vector<Command> out;
  scanner.feed("c\r\nS\r\nl1,1\r\nO1,2,11,", out);
  scanner.feed("16,1\r\nN1,1.5,0,-0.25\rCu", out);
  scanner.feed(std::string(1, kReinitialize) + "\n\n", out);
  ASSERT_EQ(out.size(), 8u);
  EXPECT_EQ(out[0].letter, 'c');
  EXPECT_EQ(out[1].letter, 'S');
  EXPECT_EQ(out[2].letter, 'l');
  EXPECT_EQ(out[2].parameters, "1,1");
  EXPECT_EQ(out[3].letter, 'O');
  EXPECT_EQ(out[3].parameters, "1,2,11,16,1");
  EXPECT_EQ(out[4].letter, 'N');
  EXPECT_EQ(*parse_parameters(out[4].parameters), (std::vector<double>{1, 1.5, 0, -0.25}));
  EXPECT_EQ(out[5].letter, 'C');
  EXPECT_EQ(out[6].letter, 'u');
  EXPECT_EQ(out[7].letter, kReinitialize);
  EXPECT_FALSE(parse_parameters("1,x"));
  EXPECT_TRUE(parse_parameters("")->empty());
}

TEST(FastrakCommands, DriverCommandText) {
  EXPECT_EQ(station_command('l', 2, std::vector<double>{1}), "l2,1");
  EXPECT_EQ(station_command('N', 1, std::vector<double>{1.5, 0, -0.25}), "N1,1.5000,0,-0.2500");
  EXPECT_EQ(station_command('R', 3), "R3");
  EXPECT_EQ(output_list_command(1, std::vector<int>{2, 11, 16, 1}), "O1,2,11,16,1");
}

}  // namespace
}  // namespace scanpaint::tracking::fastrak
