#include "floornav/robot/p2os_protocol.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "floornav/core/testing/test_support.h"

namespace floornav::robot::p2os {
namespace {

struct CapturedFrame {
  double time_s = 0;
  bool from_robot = false;
  std::vector<std::uint8_t> bytes;
  std::string comment;
};

std::vector<CapturedFrame> ReadCapture(const std::string& relative) {
  std::ifstream in(floornav::testing::DataPath(relative));
  std::vector<CapturedFrame> frames;
  std::string line;
  while (std::getline(in, line)) {
    CapturedFrame f;
    const auto hash = line.find('#');
    if (hash != std::string::npos) {
      f.comment = line.substr(hash + 2);
      line = line.substr(0, hash);
    }
    std::istringstream words(line);
    std::string dir;
    if (!(words >> f.time_s >> dir)) continue;
    f.from_robot = dir == "<";
    std::string hex;
    while (words >> hex) f.bytes.push_back(static_cast<std::uint8_t>(std::stoi(hex, nullptr, 16)));
    frames.push_back(f);
  }
  return frames;
}

std::vector<std::uint8_t> Payload(const CapturedFrame& f) {
  return {f.bytes.begin() + 3, f.bytes.end() - 2};
}

class CaptureTest : public ::testing::TestWithParam<const char*> {};

TEST_P(CaptureTest, EveryCapturedFrameParsesWithAValidChecksum) {
  FLOORNAV_REQUIRE_DATA(GetParam());
  const auto frames = ReadCapture(GetParam());
  ASSERT_GT(frames.size(), 40u);
  for (const auto& f : frames) {
    PacketParser parser;
    const auto packets = parser.Feed(f.bytes);
    ASSERT_EQ(packets.size(), 1u) << f.time_s;
    EXPECT_EQ(parser.bad_checksums(), 0);
    EXPECT_EQ(packets[0], Payload(f));
  }
}

TEST_P(CaptureTest, OurCommandsAreByteForByteTheCapturedOnes) {
  FLOORNAV_REQUIRE_DATA(GetParam());
  int checked = 0;
  for (const auto& f : ReadCapture(GetParam())) {
    if (f.from_robot) continue;
    std::vector<std::uint8_t> ours;
    const std::string& c = f.comment;
    if (c == "SYNC0" || c == "PULSE")
      ours = EncodeCommand(Command::kSync0);
    else if (c == "SYNC1" || c == "OPEN")
      ours = EncodeCommand(Command::kOpen);
    else if (c == "SYNC2" || c == "CLOSE")
      ours = EncodeCommand(Command::kClose);
    else if (c == "ENABLE 1")
      ours = EncodeCommand(Command::kEnable, 1);
    else if (c == "SONAR 1")
      ours = EncodeCommand(Command::kSonar, 1);
    else if (c == "VEL 200 mm/s")
      ours = EncodeCommand(Command::kVel, 200);
    else if (c == "VEL -100 mm/s")
      ours = EncodeCommand(Command::kVel, -100);
    else if (c == "RVEL 20 deg/s")
      ours = EncodeCommand(Command::kRvel, 20);
    else if (c == "RVEL 0")
      ours = EncodeCommand(Command::kRvel, 0);
    else if (c == "STOP")
      ours = EncodeCommand(Command::kStop);
    else
      FAIL() << "unexpected command in capture: " << c;
    EXPECT_EQ(ours, f.bytes) << c;
    ++checked;
  }
  EXPECT_EQ(checked, 13);
}

TEST_P(CaptureTest, Sync2ReplyNamesTheRobotProfile) {
  FLOORNAV_REQUIRE_DATA(GetParam());
  const auto frames = ReadCapture(GetParam());
  // The third robot frame answers SYNC2.
  std::vector<CapturedFrame> replies;
  for (const auto& f : frames)
    if (f.from_robot) replies.push_back(f);
  auto identity = DecodeSync2Reply(Payload(replies[2]));
  ASSERT_TRUE(identity) << identity.error().message;
  EXPECT_EQ(identity->name, "AMRISim");
  EXPECT_EQ(identity->robot_class, "Pioneer");
  EXPECT_TRUE(identity->subclass == "p3dx" || identity->subclass == "p3dx-sh");
  EXPECT_TRUE(ProfileFor(identity->subclass));
  EXPECT_EQ(EncodeSync2Reply(*identity), replies[2].bytes);
}

TEST_P(CaptureTest, SipsCarryAllSixteenSonarsAndTheTurnTheClientCommanded) {
  FLOORNAV_REQUIRE_DATA(GetParam());
  std::vector<Sip> sips;
  for (const auto& f : ReadCapture(GetParam())) {
    if (!f.from_robot || !IsSip(Payload(f))) continue;
    auto sip = DecodeSip(Payload(f));
    ASSERT_TRUE(sip) << sip.error().message;
    EXPECT_EQ(sip->sonar.size(), 16u);
    for (int i = 0; i < 16; ++i) EXPECT_EQ(sip->sonar[i].index, i);
    sips.push_back(*sip);
  }
  ASSERT_GT(sips.size(), 30u);
  // RVEL 20 deg/s for about 2 s: about 40 degrees of heading at the end.
  const double final_deg = RadToDeg(sips.back().theta_raw * 2 * kPi / 4096.0);
  EXPECT_NEAR(final_deg, 40.0, 5.0);
  EXPECT_GT(sips.back().x_raw, 0);
  // Re-encoding a decoded SIP gives back the same fields.
  auto round = DecodeSip(EncodeSipPayload(sips[20]));
  ASSERT_TRUE(round);
  EXPECT_EQ(round->x_raw, sips[20].x_raw);
  EXPECT_EQ(round->theta_raw, sips[20].theta_raw);
  EXPECT_EQ(round->sonar.size(), 16u);
  EXPECT_EQ(round->sonar[5].range_raw, sips[20].sonar[5].range_raw);
}

TEST_P(CaptureTest, ParserSurvivesGarbageAndReadsSplitAnywhere) {
  FLOORNAV_REQUIRE_DATA(GetParam());
  std::vector<std::uint8_t> stream;
  std::vector<std::vector<std::uint8_t>> expected;
  std::mt19937 rng(3);
  for (const auto& f : ReadCapture(GetParam())) {
    if (!f.from_robot) continue;
    for (int i = 0; i < 3; ++i) stream.push_back(static_cast<std::uint8_t>(rng() % 250));
    stream.push_back(0xFA);  // a lone header byte inside garbage
    stream.insert(stream.end(), f.bytes.begin(), f.bytes.end());
    expected.push_back(Payload(f));
  }
  PacketParser parser;
  std::vector<std::vector<std::uint8_t>> got;
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 7, stream.size() - at);
    for (auto& p : parser.Feed({stream.data() + at, n})) got.push_back(p);
    at += n;
  }
  EXPECT_EQ(got, expected);
  EXPECT_GT(parser.skipped_bytes(), 0);
}

INSTANTIATE_TEST_SUITE_P(RealSessions, CaptureTest,
                         ::testing::Values("p2os/session-p3dx.txt", "p2os/session-p3dx-sh.txt"));

TEST(PacketParserTest, BadChecksumIsDroppedAndCountedAndTheNextPacketStillParses) {
  auto bad = EncodeCommand(Command::kVel, 300);
  bad.back() ^= 0x55;
  const auto good = EncodeCommand(Command::kRvel, -15);
  std::vector<std::uint8_t> stream = bad;
  stream.insert(stream.end(), good.begin(), good.end());
  PacketParser parser;
  const auto packets = parser.Feed(stream);
  ASSERT_EQ(packets.size(), 1u);
  EXPECT_EQ(parser.bad_checksums(), 1);
  auto command = DecodeCommand(packets[0]);
  ASSERT_TRUE(command);
  EXPECT_EQ(command->number, static_cast<int>(Command::kRvel));
  EXPECT_EQ(command->int_argument, -15);
}

TEST(PacketParserTest, ChecksumOfOddLengthXorsTheLastByte) {
  const std::uint8_t payload[] = {0x12, 0x34, 0x56};
  EXPECT_EQ(Checksum(payload), 0x1234 ^ 0x56);
}

TEST(OdometryUnwrapperTest, PositionCountersUnwrapAcross15Bits) {
  auto profile = ProfileFor("p3dx-sh");
  ASSERT_TRUE(profile);
  OdometryUnwrapper unwrapper(*profile);
  Sip sip;
  double last_x = 0;
  // Drive forward 40 m in 1 mm units: the 15-bit counter wraps at 32.768 m.
  for (int mm = 0; mm <= 40000; mm += 250) {
    sip.x_raw = static_cast<std::uint16_t>(mm & 0x7FFF);
    last_x = unwrapper.Update(sip).x;
  }
  EXPECT_NEAR(last_x, 40.0, 1e-9);
  // And backward through zero.
  for (int mm = 40000; mm >= -3000; mm -= 250) {
    sip.x_raw = static_cast<std::uint16_t>(mm & 0x7FFF);
    last_x = unwrapper.Update(sip).x;
  }
  EXPECT_NEAR(last_x, -3.0, 1e-9);
}

TEST(GyroPacketTest, ReadingsRoundTripAndConvertToRadiansCounterClockwise) {
  const std::vector<GyroReading> readings = {
      GyroReadingFor(0.5, 1.0, 31), GyroReadingFor(-1.0, 1.0, 32), {kGyroZeroRaw, 33}};
  const auto payload = EncodeGyroPayload(readings);
  ASSERT_TRUE(IsGyroPacket(payload));
  EXPECT_EQ(payload.size(), 2u + 3u * readings.size());
  auto decoded = DecodeGyroPacket(payload);
  ASSERT_TRUE(decoded) << decoded.error().message;
  ASSERT_EQ(decoded->size(), 3u);
  // One ADC count is 0.59 deg/s: the rate comes back within half a count.
  EXPECT_NEAR(GyroRateRadps((*decoded)[0], 1.0), 0.5, DegToRad(0.3));
  EXPECT_NEAR(GyroRateRadps((*decoded)[1], 1.0), -1.0, DegToRad(0.3));
  EXPECT_EQ(GyroRateRadps((*decoded)[2], 1.0), 0.0);
  EXPECT_EQ((*decoded)[1].temperature, 32);
  // A left (counter-clockwise) turn reads below the rest value, as ARCOS's gyro does.
  EXPECT_LT((*decoded)[0].rate_raw, kGyroZeroRaw);
  EXPECT_EQ(GyroReadingFor(100.0, 1.0, 0).rate_raw, 0);  // clamped to the ADC's range
}

TEST(GyroPacketTest, AShortPacketIsRefused) {
  auto payload = EncodeGyroPayload(std::vector<GyroReading>(4));
  payload.pop_back();
  EXPECT_FALSE(DecodeGyroPacket(payload));
  const std::vector<std::uint8_t> no_count = {kGyroPacketType};
  EXPECT_FALSE(DecodeGyroPacket(no_count));
}

TEST(ProfileTest, UnknownProfileIsNotFound) {
  EXPECT_EQ(ProfileFor("robuter").error().code, ErrorCode::kNotFound);
  EXPECT_EQ(PioneerP3dxSonarPoses().size(), 16u);
}

TEST(ConfigPacketTest, RoundTripsEveryFieldAndTheOptionalFirmwareVersion) {
  RobotConfig c;
  c.type = "Pioneer";
  c.subtype = "p3dx-sh";
  c.name = "lab";
  c.host_baud = 2;
  c.watchdog_ms = 1500;
  c.pid[9] = 7;
  c.shutdown_decivolts = 110;
  for (const auto& version : {std::optional<std::string>(), std::optional<std::string>("1.9")}) {
    c.firmware_version = version;
    const auto packet = EncodeConfigPacket(c);
    PacketParser parser;
    const auto payloads = parser.Feed(packet);
    ASSERT_EQ(payloads.size(), 1u);
    auto decoded = DecodeConfigPacket(payloads[0]);
    ASSERT_TRUE(decoded) << decoded.error().message;
    EXPECT_EQ(decoded->subtype, "p3dx-sh");
    EXPECT_EQ(decoded->name, "lab");
    EXPECT_EQ(HostBaudRate(decoded->host_baud), 38400);
    EXPECT_EQ(decoded->watchdog_ms, 1500);
    EXPECT_EQ(decoded->pid[9], 7);
    EXPECT_EQ(decoded->shutdown_decivolts, 110);
    EXPECT_EQ(decoded->firmware_version, version);
    // A packet cut short is refused, not read past its end.
    const std::vector<std::uint8_t> cut(payloads[0].begin(), payloads[0].begin() + 30);
    EXPECT_FALSE(DecodeConfigPacket(cut));
  }
}

}  // namespace
}  // namespace floornav::robot::p2os
