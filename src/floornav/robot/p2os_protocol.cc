#include "floornav/robot/p2os_protocol.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace floornav::robot::p2os {

std::uint16_t Checksum(std::span<const std::uint8_t> payload) {
  std::uint32_t sum = 0;
  std::size_t i = 0;
  for (; i + 1 < payload.size(); i += 2) {
    sum += (static_cast<std::uint32_t>(payload[i]) << 8) | payload[i + 1];
    sum &= 0xFFFF;
  }
  if (i < payload.size()) sum ^= payload[i];
  return static_cast<std::uint16_t>(sum);
}

std::vector<std::uint8_t> EncodePacket(std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> packet;
  packet.reserve(payload.size() + 5);
  packet.push_back(kHeader0);
  packet.push_back(kHeader1);
  packet.push_back(static_cast<std::uint8_t>(payload.size() + 2));
  packet.insert(packet.end(), payload.begin(), payload.end());
  const std::uint16_t sum = Checksum(payload);
  packet.push_back(static_cast<std::uint8_t>(sum >> 8));
  packet.push_back(static_cast<std::uint8_t>(sum & 0xFF));
  return packet;
}

std::vector<std::uint8_t> EncodeCommand(Command command) {
  const std::uint8_t payload[] = {static_cast<std::uint8_t>(command)};
  return EncodePacket(payload);
}

std::vector<std::uint8_t> EncodeCommand(Command command, int argument) {
  const int magnitude = std::min(std::abs(argument), 0xFFFF);
  const std::uint8_t payload[] = {static_cast<std::uint8_t>(command),
                                  argument < 0 ? kArgNegative : kArgPositive,
                                  static_cast<std::uint8_t>(magnitude & 0xFF),
                                  static_cast<std::uint8_t>((magnitude >> 8) & 0xFF)};
  return EncodePacket(payload);
}

std::vector<std::uint8_t> EncodeVel2(int left_units, int right_units) {
  left_units = std::clamp(left_units, -128, 127);
  right_units = std::clamp(right_units, -128, 127);
  const std::uint8_t payload[] = {static_cast<std::uint8_t>(Command::kVel2), kArgPositive,
                                  static_cast<std::uint8_t>(right_units & 0xFF),
                                  static_cast<std::uint8_t>(left_units & 0xFF)};
  return EncodePacket(payload);
}

std::vector<std::vector<std::uint8_t>> PacketParser::Feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  std::vector<std::vector<std::uint8_t>> packets;
  std::size_t pos = 0;
  while (true) {
    // Find a header.
    while (pos + 1 < buffer_.size() &&
           !(buffer_[pos] == kHeader0 && buffer_[pos + 1] == kHeader1)) {
      ++pos;
      ++skipped_bytes_;
    }
    if (pos + 3 > buffer_.size()) break;
    const std::size_t count = buffer_[pos + 2];
    if (count < 3 || count > kMaxPayload + 2) {
      // Not a real packet start: skip this header byte and look again.
      ++pos;
      ++skipped_bytes_;
      continue;
    }
    if (pos + 3 + count > buffer_.size()) break;  // wait for the rest
    const auto* payload = buffer_.data() + pos + 3;
    const std::size_t payload_size = count - 2;
    const std::uint16_t sent = static_cast<std::uint16_t>((buffer_[pos + 3 + payload_size] << 8) |
                                                          buffer_[pos + 4 + payload_size]);
    if (sent == Checksum({payload, payload_size})) {
      packets.emplace_back(payload, payload + payload_size);
      pos += 3 + count;
    } else {
      ++bad_checksums_;
      ++pos;  // resynchronise on the next header after this one
    }
  }
  // Keep a trailing 0xFA: it may begin the next header.
  if (pos < buffer_.size() && pos + 1 == buffer_.size() && buffer_[pos] != kHeader0) {
    ++skipped_bytes_;
    ++pos;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
  if (buffer_.size() > 4096) {  // never grow without bound on a stream of garbage
    skipped_bytes_ += static_cast<int>(buffer_.size());
    buffer_.clear();
  }
  return packets;
}

Expected<DecodedCommand> DecodeCommand(std::span<const std::uint8_t> payload) {
  if (payload.empty()) return MakeError(ErrorCode::kProtocol, "empty command packet");
  DecodedCommand c;
  c.number = payload[0];
  if (payload.size() == 1) return c;
  const std::uint8_t type = payload[1];
  if (type == kArgPositive || type == kArgNegative) {
    if (payload.size() < 4) return MakeError(ErrorCode::kProtocol, "short integer argument");
    const int magnitude = payload[2] | (payload[3] << 8);
    c.int_argument = type == kArgNegative ? -magnitude : magnitude;
    return c;
  }
  if (type == kArgString) {
    if (payload.size() < 3 || payload.size() < 3u + payload[2]) {
      return MakeError(ErrorCode::kProtocol, "short string argument");
    }
    c.string_argument = std::string(payload.begin() + 3, payload.begin() + 3 + payload[2]);
    return c;
  }
  return MakeError(ErrorCode::kProtocol, "unknown argument type 0x{:02x}", type);
}

Expected<RobotIdentity> DecodeSync2Reply(std::span<const std::uint8_t> payload) {
  if (payload.empty() || payload[0] != static_cast<std::uint8_t>(Command::kSync2)) {
    return MakeError(ErrorCode::kProtocol, "not a SYNC2 reply");
  }
  std::vector<std::string> fields;
  std::string current;
  for (std::size_t i = 1; i < payload.size(); ++i) {
    if (payload[i] == 0) {
      fields.push_back(current);
      current.clear();
    } else {
      current.push_back(static_cast<char>(payload[i]));
    }
  }
  if (fields.size() < 3) {
    return MakeError(ErrorCode::kProtocol, "SYNC2 reply holds {} names, expected 3", fields.size());
  }
  return RobotIdentity{fields[0], fields[1], fields[2]};
}

std::vector<std::uint8_t> EncodeSync2Reply(const RobotIdentity& identity) {
  std::vector<std::uint8_t> payload{static_cast<std::uint8_t>(Command::kSync2)};
  for (const auto* s : {&identity.name, &identity.robot_class, &identity.subclass}) {
    payload.insert(payload.end(), s->begin(), s->end());
    payload.push_back(0);
  }
  return EncodePacket(payload);
}

bool IsSip(std::span<const std::uint8_t> payload) {
  return !payload.empty() && (payload[0] == 0x32 || payload[0] == 0x33);
}

namespace {
std::uint16_t U16(std::span<const std::uint8_t> p, std::size_t i) {
  return static_cast<std::uint16_t>(p[i] | (p[i + 1] << 8));
}
void PutU16(std::vector<std::uint8_t>& p, std::uint16_t v) {
  p.push_back(static_cast<std::uint8_t>(v & 0xFF));
  p.push_back(static_cast<std::uint8_t>(v >> 8));
}
constexpr std::size_t kSipFixedBytes = 20;  // type .. sonar count
}  // namespace

Expected<Sip> DecodeSip(std::span<const std::uint8_t> payload) {
  if (!IsSip(payload)) return MakeError(ErrorCode::kProtocol, "not a standard SIP");
  if (payload.size() < kSipFixedBytes) {
    return MakeError(ErrorCode::kProtocol, "SIP too short ({} bytes)", payload.size());
  }
  Sip sip;
  sip.motors_moving = payload[0] == 0x33;
  sip.x_raw = U16(payload, 1) & 0x7FFF;
  sip.y_raw = U16(payload, 3) & 0x7FFF;
  sip.theta_raw = static_cast<std::int16_t>(U16(payload, 5));
  sip.left_vel = static_cast<std::int16_t>(U16(payload, 7));
  sip.right_vel = static_cast<std::int16_t>(U16(payload, 9));
  sip.battery_decivolts = payload[11];
  sip.stall_bumpers = U16(payload, 12);
  // 14-15: control (heading setpoint), 16-17: flags, 18: compass, 19: sonar count.
  sip.flags = U16(payload, 16);
  const int count = payload[19];
  if (payload.size() < kSipFixedBytes + 3u * count) {
    return MakeError(ErrorCode::kProtocol, "SIP announces {} sonar readings but is too short",
                     count);
  }
  for (int i = 0; i < count; ++i) {
    const std::size_t at = kSipFixedBytes + 3u * i;
    sip.sonar.push_back({payload[at], U16(payload, at + 1)});
  }
  return sip;
}

std::vector<std::uint8_t> EncodeSipPayload(const Sip& sip) {
  std::vector<std::uint8_t> p;
  p.push_back(sip.motors_moving ? 0x33 : 0x32);
  PutU16(p, sip.x_raw & 0x7FFF);
  PutU16(p, sip.y_raw & 0x7FFF);
  PutU16(p, static_cast<std::uint16_t>(sip.theta_raw));
  PutU16(p, static_cast<std::uint16_t>(sip.left_vel));
  PutU16(p, static_cast<std::uint16_t>(sip.right_vel));
  p.push_back(sip.battery_decivolts);
  PutU16(p, sip.stall_bumpers);
  PutU16(p, 0);  // control
  PutU16(p, sip.flags);
  p.push_back(0);  // compass
  p.push_back(static_cast<std::uint8_t>(sip.sonar.size()));
  for (const auto& s : sip.sonar) {
    p.push_back(static_cast<std::uint8_t>(s.index));
    PutU16(p, s.range_raw);
  }
  // grip state, anport, analog, digin, digout, battery x10 (u16), then zeroed newer fields.
  const std::uint8_t head[] = {0, 0, 0, 0xFF, 0xFF};
  p.insert(p.end(), std::begin(head), std::end(head));
  PutU16(p, sip.battery_decivolts);
  p.insert(p.end(), 9, 0);
  return p;
}

bool IsGyroPacket(std::span<const std::uint8_t> payload) {
  return !payload.empty() && payload[0] == kGyroPacketType;
}

Expected<std::vector<GyroReading>> DecodeGyroPacket(std::span<const std::uint8_t> payload) {
  if (!IsGyroPacket(payload)) return MakeError(ErrorCode::kProtocol, "not a gyro packet");
  if (payload.size() < 2) return MakeError(ErrorCode::kProtocol, "gyro packet without a count");
  const std::size_t count = payload[1];
  if (payload.size() < 2 + 3 * count)
    return MakeError(ErrorCode::kProtocol, "gyro packet announces {} readings but is too short",
                     count);
  std::vector<GyroReading> readings;
  readings.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t at = 2 + 3 * i;
    readings.push_back({U16(payload, at), payload[at + 2]});
  }
  return readings;
}

std::vector<std::uint8_t> EncodeGyroPayload(std::span<const GyroReading> readings) {
  const std::size_t count = std::min(readings.size(), (kMaxPayload - 2) / 3);
  std::vector<std::uint8_t> p = {kGyroPacketType, static_cast<std::uint8_t>(count)};
  for (std::size_t i = 0; i < count; ++i) {
    PutU16(p, readings[i].rate_raw);
    p.push_back(readings[i].temperature);
  }
  return p;
}

namespace {
constexpr double kGyroDegPerSecPerCount = 5.0 / 1023.0 * 300.0 / 2.5;
}  // namespace

double GyroRateRadps(const GyroReading& reading, double scaler) {
  return -DegToRad((reading.rate_raw - kGyroZeroRaw) * kGyroDegPerSecPerCount * scaler);
}

GyroReading GyroReadingFor(double rate_radps, double scaler, std::uint8_t temperature) {
  const double counts = -RadToDeg(rate_radps) / (kGyroDegPerSecPerCount * scaler);
  const long raw = std::clamp<long>(kGyroZeroRaw + std::lround(counts), 0, 1023);
  return {static_cast<std::uint16_t>(raw), temperature};
}

bool IsConfigPacket(std::span<const std::uint8_t> payload) {
  return !payload.empty() && payload[0] == kConfigPacketType;
}

namespace {

// Reads a config packet's fields in order; a field past the end marks the packet short.
class FieldReader {
 public:
  explicit FieldReader(std::span<const std::uint8_t> p) : p_(p), at_(1) {}
  bool short_read() const { return short_; }
  bool at_end() const { return at_ >= p_.size(); }
  std::uint8_t U8() {
    if (at_ + 1 > p_.size()) return Short<std::uint8_t>();
    return p_[at_++];
  }
  std::uint16_t U16() {
    if (at_ + 2 > p_.size()) return Short<std::uint16_t>();
    const std::uint16_t v = U16At(at_);
    at_ += 2;
    return v;
  }
  std::string Str() {
    std::string s;
    while (at_ < p_.size() && p_[at_] != 0) s.push_back(static_cast<char>(p_[at_++]));
    if (at_ >= p_.size()) return Short<std::string>();
    ++at_;  // the terminating zero
    return s;
  }

 private:
  template <class T>
  T Short() {
    short_ = true;
    at_ = p_.size();
    return T{};
  }
  std::uint16_t U16At(std::size_t i) const {
    return static_cast<std::uint16_t>(p_[i] | (p_[i + 1] << 8));
  }
  std::span<const std::uint8_t> p_;
  std::size_t at_;
  bool short_ = false;
};

// The fields of a config packet in ARCOS order, read or written by `io` (FieldReader or
// FieldWriter); the firmware version is handled by the callers.
template <class Io>
void ConfigFields(RobotConfig& c, Io& io) {
  io.Str(c.type);
  io.Str(c.subtype);
  io.Str(c.serial_number);
  io.U8(c.four_motors);
  for (auto* f :
       {&c.rot_vel_top, &c.trans_vel_top, &c.rot_accel_top, &c.trans_accel_top, &c.pwm_max})
    io.U16(*f);
  io.Str(c.name);
  for (auto* f : {&c.sip_cycle_ms, &c.host_baud, &c.aux1_baud}) io.U8(*f);
  io.U16(c.has_gripper);
  io.U16(c.front_sonar);
  io.U8(c.rear_sonar);
  for (auto* f : {&c.low_battery_decivolts, &c.rev_count, &c.watchdog_ms}) io.U16(*f);
  io.U8(c.normal_motor_packets);
  for (auto* f :
       {&c.stall_val, &c.stall_count, &c.joy_vel, &c.joy_rot_vel, &c.rot_vel_max, &c.trans_vel_max})
    io.U16(*f);
  for (auto& f : c.pid) io.U16(f);
  for (auto* f : {&c.front_bumps, &c.rear_bumps, &c.has_charger, &c.sonar_cycle_ms, &c.reset_baud,
                  &c.gyro_type})
    io.U8(*f);
  io.U16(c.drift_factor);
  io.U8(c.aux2_baud);
  io.U8(c.aux3_baud);
  io.U16(c.ticks_mm);
  io.U16(c.shutdown_decivolts);
}

struct ReadInto {
  FieldReader& r;
  void Str(std::string& s) { s = r.Str(); }
  void U8(std::uint8_t& v) { v = r.U8(); }
  void U16(std::uint16_t& v) { v = r.U16(); }
};

struct WriteFrom {
  std::vector<std::uint8_t>& p;
  void Str(const std::string& s) {
    p.insert(p.end(), s.begin(), s.end());
    p.push_back(0);
  }
  void U8(std::uint8_t v) { p.push_back(v); }
  void U16(std::uint16_t v) {
    p.push_back(static_cast<std::uint8_t>(v & 0xFF));
    p.push_back(static_cast<std::uint8_t>(v >> 8));
  }
};

}  // namespace

Expected<RobotConfig> DecodeConfigPacket(std::span<const std::uint8_t> payload) {
  if (!IsConfigPacket(payload)) return MakeError(ErrorCode::kProtocol, "not a config packet");
  RobotConfig config;
  FieldReader reader(payload);
  ReadInto in{reader};
  ConfigFields(config, in);
  if (reader.short_read())
    return MakeError(ErrorCode::kProtocol, "config packet too short ({} bytes)", payload.size());
  if (!reader.at_end()) {
    std::string version = reader.Str();
    if (!reader.short_read()) config.firmware_version = version;
  }
  return config;
}

std::vector<std::uint8_t> EncodeConfigPacket(const RobotConfig& config) {
  std::vector<std::uint8_t> payload{kConfigPacketType};
  WriteFrom out{payload};
  RobotConfig copy = config;
  ConfigFields(copy, out);
  if (config.firmware_version) out.Str(*config.firmware_version);
  return EncodePacket(payload);
}

int HostBaudRate(int index) {
  constexpr int kRates[] = {9600, 19200, 38400, 57600, 115200};
  return index >= 0 && index < 5 ? kRates[index] : 0;
}

std::vector<Pose2> PioneerP3dxSonarPoses() {
  // x mm, y mm, heading deg (p2os robot parameters of the P3-DX).
  constexpr double kTable[16][3] = {
      {69, 136, 90},     {114, 119, 50},     {148, 78, 30},     {166, 27, 10},
      {166, -27, -10},   {148, -78, -30},    {114, -119, -50},  {69, -136, -90},
      {-157, -136, -90}, {-203, -119, -130}, {-236, -78, -150}, {-253, -27, -170},
      {-253, 27, 170},   {-236, 78, 150},    {-203, 119, 130},  {-157, 136, 90}};
  std::vector<Pose2> poses;
  for (const auto& row : kTable)
    poses.push_back({row[0] / 1000.0, row[1] / 1000.0, DegToRad(row[2])});
  return poses;
}

Expected<RobotProfile> ProfileFor(const std::string& subclass) {
  RobotProfile profile;
  profile.subclass = subclass;
  profile.sonar_poses = PioneerP3dxSonarPoses();
  if (subclass == "p3dx") {
    profile.dist_conv_m_per_unit = 0.000485;
    return profile;
  }
  if (subclass == "p3dx-sh") {
    profile.dist_conv_m_per_unit = 0.001;
    return profile;
  }
  return MakeError(ErrorCode::kNotFound, "unknown robot profile '{}' (known: p3dx, p3dx-sh)",
                   subclass);
}

Pose2 OdometryUnwrapper::Update(const Sip& sip) {
  auto step = [](std::uint16_t now, std::uint16_t last) {
    int d = static_cast<int>(now) - static_cast<int>(last);
    if (d > 0x4000) d -= 0x8000;
    if (d < -0x4000) d += 0x8000;
    return d;
  };
  if (!initialised_) {
    initialised_ = true;
    // Counters start at zero on a fresh connection; values near 2^15 are small negatives.
    x_units_ = sip.x_raw > 0x4000 ? sip.x_raw - 0x8000 : sip.x_raw;
    y_units_ = sip.y_raw > 0x4000 ? sip.y_raw - 0x8000 : sip.y_raw;
  } else {
    x_units_ += step(sip.x_raw, last_x_);
    y_units_ += step(sip.y_raw, last_y_);
  }
  last_x_ = sip.x_raw;
  last_y_ = sip.y_raw;
  return {x_units_ * profile_.dist_conv_m_per_unit, y_units_ * profile_.dist_conv_m_per_unit,
          NormalizeAngle(sip.theta_raw * profile_.angle_conv_rad_per_unit)};
}

}  // namespace floornav::robot::p2os
