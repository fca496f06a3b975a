// The P2OS / ARCOS protocol of MobileRobots Pioneer bases, as pure encode/decode functions.
//
// Packet: 0xFA 0xFB, a byte count N (payload bytes + 2), the payload, then a 16-bit checksum
// sent high byte first. The checksum adds the payload as big-endian 16-bit words (mod 2^16) and
// XORs a trailing odd byte. A command payload is the command number, then optionally an
// argument type (0x3B positive integer, 0x1B negative integer given as its absolute value,
// 0x2B string) and the argument (16-bit little-endian integer, or length-prefixed string).
// The robot answers with server information packets (SIPs, type 0x32/0x33 "motors stopped /
// moving") about every 100 ms: odometry counters, wheel speeds, battery, flags, sonar.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "floornav/core/error.h"
#include "floornav/core/geometry.h"

namespace floornav::robot::p2os {

inline constexpr std::uint8_t kHeader0 = 0xFA;
inline constexpr std::uint8_t kHeader1 = 0xFB;
inline constexpr std::uint8_t kArgPositive = 0x3B;
inline constexpr std::uint8_t kArgNegative = 0x1B;
inline constexpr std::uint8_t kArgString = 0x2B;
inline constexpr std::size_t kMaxPayload = 200;  // a byte count is at most 249 in ARCOS

// Command numbers (ARCOS). SYNC0/1/2 share 0/1/2 with PULSE/OPEN/CLOSE before the connection.
enum class Command : std::uint8_t {
  kSync0 = 0,
  kSync1 = 1,
  kSync2 = 2,
  kPulse = 0,
  kOpen = 1,
  kClose = 2,
  kPolling = 3,
  kEnable = 4,
  kSetA = 5,
  kSetV = 6,
  kSetO = 7,
  kSetRv = 10,
  kVel = 11,
  kHead = 12,
  kDHead = 13,
  kConfig = 18,
  kEncoder = 19,
  kRvel = 21,
  kSetRa = 23,
  kSonar = 28,
  kStop = 29,
  kVel2 = 32,
  kEStop = 55,
  kGyro = 58,  // 1: stream GYROpac packets (an analog gyro, GyroType 1), 0: stop
};

std::uint16_t Checksum(std::span<const std::uint8_t> payload);
// The full packet (header, count, payload, checksum). payload.size() <= kMaxPayload.
std::vector<std::uint8_t> EncodePacket(std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> EncodeCommand(Command command);
// Integer argument; negative values use the 0x1B argument type.
std::vector<std::uint8_t> EncodeCommand(Command command, int argument);
// VEL2: independent wheel speeds in the robot's VEL2 units (signed bytes, left high).
std::vector<std::uint8_t> EncodeVel2(int left_units, int right_units);

// Incremental packet parser: feed it bytes as they arrive (any split); it returns each complete
// payload whose checksum is right. Garbage before a header is skipped, a bad checksum or an
// impossible byte count drops the packet; both are counted.
class PacketParser {
 public:
  std::vector<std::vector<std::uint8_t>> Feed(std::span<const std::uint8_t> bytes);
  int bad_checksums() const { return bad_checksums_; }
  int skipped_bytes() const { return skipped_bytes_; }
  // Bytes held for a packet not yet complete (at most 4096 plus one read).
  std::size_t buffered() const { return buffer_.size(); }

 private:
  std::vector<std::uint8_t> buffer_;
  int bad_checksums_ = 0;
  int skipped_bytes_ = 0;
};

// A decoded command (the emulator's side).
struct DecodedCommand {
  std::uint8_t number = 0;
  std::optional<int> int_argument;
  std::optional<std::string> string_argument;
};
Expected<DecodedCommand> DecodeCommand(std::span<const std::uint8_t> payload);

// The SYNC2 reply: robot name, class and subclass (the robot profile, e.g. "p3dx").
struct RobotIdentity {
  std::string name;
  std::string robot_class;
  std::string subclass;
};
Expected<RobotIdentity> DecodeSync2Reply(std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> EncodeSync2Reply(const RobotIdentity& identity);

// The standard SIP fields floornav uses, in raw robot units.
struct Sip {
  bool motors_moving = false;  // type 0x33
  std::uint16_t x_raw = 0;     // 15-bit wrapping position counters
  std::uint16_t y_raw = 0;
  std::int16_t theta_raw = 0;  // absolute heading, angle units
  std::int16_t left_vel = 0;   // wheel speeds, velocity units
  std::int16_t right_vel = 0;
  std::uint8_t battery_decivolts = 0;
  std::uint16_t stall_bumpers = 0;
  std::uint16_t flags = 0;
  struct SonarReading {
    int index = 0;
    std::uint16_t range_raw = 0;
  };
  std::vector<SonarReading> sonar;  // only the transducers updated since the last SIP
};
bool IsSip(std::span<const std::uint8_t> payload);
Expected<Sip> DecodeSip(std::span<const std::uint8_t> payload);
// A standard SIP payload (for the emulator), with the trailing fields ARCOS sends zeroed.
std::vector<std::uint8_t> EncodeSipPayload(const Sip& sip);

// The configuration packet (type 0x20) ARCOS sends in answer to CONFIG: what the robot's
// firmware is set to, as its configuration tool shows it. Fields in ARCOS order; only those
// floornav reads or reports are named, the rest are carried so that encoding round-trips.
// Firmware older than ARCOS 1.x ends after shutdown_decivolts (no version string).
struct RobotConfig {
  std::string type;     // "Pioneer"
  std::string subtype;  // "p3dx", "p3dx-sh"
  std::string serial_number;
  std::uint8_t four_motors = 0;
  std::uint16_t rot_vel_top = 0;    // deg/s
  std::uint16_t trans_vel_top = 0;  // mm/s
  std::uint16_t rot_accel_top = 0;
  std::uint16_t trans_accel_top = 0;
  std::uint16_t pwm_max = 0;
  std::string name;
  std::uint8_t sip_cycle_ms = 100;
  std::uint8_t host_baud = 0;  // index: 0 9600, 1 19200, 2 38400, 3 57600, 4 115200
  std::uint8_t aux1_baud = 0;
  std::uint16_t has_gripper = 0;
  std::uint16_t front_sonar = 1;
  std::uint8_t rear_sonar = 1;
  std::uint16_t low_battery_decivolts = 0;
  std::uint16_t rev_count = 0;
  std::uint16_t watchdog_ms = 2000;  // 0: the firmware's command watchdog is disabled
  std::uint8_t normal_motor_packets = 0;
  std::uint16_t stall_val = 0;
  std::uint16_t stall_count = 0;
  std::uint16_t joy_vel = 0;
  std::uint16_t joy_rot_vel = 0;
  std::uint16_t rot_vel_max = 0;
  std::uint16_t trans_vel_max = 0;
  // rot accel, decel, kp, kv, ki, then trans accel, decel, kp, kv, ki
  std::uint16_t pid[10] = {};
  std::uint8_t front_bumps = 0;
  std::uint8_t rear_bumps = 0;
  std::uint8_t has_charger = 0;
  std::uint8_t sonar_cycle_ms = 40;
  std::uint8_t reset_baud = 0;
  std::uint8_t gyro_type = 0;
  std::uint16_t drift_factor = 0;
  std::uint8_t aux2_baud = 0;
  std::uint8_t aux3_baud = 0;
  std::uint16_t ticks_mm = 0;
  std::uint16_t shutdown_decivolts = 0;
  std::optional<std::string> firmware_version;  // newer firmware only
};
inline constexpr std::uint8_t kConfigPacketType = 0x20;
bool IsConfigPacket(std::span<const std::uint8_t> payload);
Expected<RobotConfig> DecodeConfigPacket(std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> EncodeConfigPacket(const RobotConfig& config);
// The baud rate a HostBaud index stands for (0 for an unknown index).
int HostBaudRate(int index);

// The gyro packet (type 0x98, GYROpac) of a Pioneer with ARCOS's analog gyro (GyroType 1),
// sent after each SIP once GYRO 1 was commanded: the readings sampled since the last one, every
// 25 ms, each a 10-bit ADC value of the yaw rate (about 512 at rest, rising for clockwise
// turns) and a temperature byte. Payload: type, count, then count x (u16 little-endian, u8).
inline constexpr std::uint8_t kGyroPacketType = 0x98;
inline constexpr double kGyroSamplePeriodS = 0.025;
inline constexpr int kGyroZeroRaw = 512;  // the ADC value at rest (2.5 V of 5 V)
struct GyroReading {
  std::uint16_t rate_raw = kGyroZeroRaw;
  std::uint8_t temperature = 0;
};
bool IsGyroPacket(std::span<const std::uint8_t> payload);
Expected<std::vector<GyroReading>> DecodeGyroPacket(std::span<const std::uint8_t> payload);
// At most (kMaxPayload - 2) / 3 readings.
std::vector<std::uint8_t> EncodeGyroPayload(std::span<const GyroReading> readings);
// A reading's yaw rate, counter-clockwise positive: (raw - zero) x 5 V / 1023 x 300 deg/s per
// 2.5 V, negated, times the robot's GyroScaler (its parameter file; 1 nominal).
double GyroRateRadps(const GyroReading& reading, double scaler);
// The raw reading of a yaw rate (the emulator's side), clamped to the ADC's 0..1023.
GyroReading GyroReadingFor(double rate_radps, double scaler, std::uint8_t temperature);

// Conversion factors of one robot model (the ARCOS robot parameter files).
struct RobotProfile {
  std::string subclass = "p3dx";
  double dist_conv_m_per_unit = 0.000485;  // position counters
  double angle_conv_rad_per_unit = 2.0 * kPi / 4096.0;
  double vel_conv_mps_per_unit = 0.001;  // wheel speeds in SIPs
  double range_conv_m_per_unit = 0.001;  // sonar ranges
  double vel2_m_per_unit = 0.020;        // VEL2 increments
  double wheel_base_m = 0.330;           // for VEL2 and wheel-speed odometry
  int sonar_count = 16;
  double gyro_scaler = 1.0;        // GyroScaler: the analog gyro's correction of its nominal scale
  std::vector<Pose2> sonar_poses;  // T_base_sonar, in the profile's order
};
// Known profiles: "p3dx" and "p3dx-sh" (1 mm per position unit). kNotFound otherwise.
Expected<RobotProfile> ProfileFor(const std::string& subclass);
// The 16-sonar ring of a Pioneer P3-DX (front arc 0..7, rear arc 8..15), metres and radians.
std::vector<Pose2> PioneerP3dxSonarPoses();

// Unwraps the 15-bit position counters into a continuous position in metres.
class OdometryUnwrapper {
 public:
  explicit OdometryUnwrapper(const RobotProfile& profile) : profile_(profile) {}
  Pose2 Update(const Sip& sip);
  void Reset() { initialised_ = false; }
  bool initialised() const { return initialised_; }

 private:
  RobotProfile profile_;
  bool initialised_ = false;
  std::uint16_t last_x_ = 0;
  std::uint16_t last_y_ = 0;
  long long x_units_ = 0;
  long long y_units_ = 0;
};

}  // namespace floornav::robot::p2os
