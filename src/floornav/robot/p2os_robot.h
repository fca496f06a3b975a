// RobotBase over the P2OS/ARCOS serial protocol (MobileRobots Pioneer family): the modern
// analog of the paper's Robuter, a differential drive with a sonar ring and onboard dead
// reckoning behind a serial link.
//
// The driver never blocks: Service() reads whatever arrived, advances the handshake
// (SYNC0, SYNC1, SYNC2, OPEN, ENABLE, SONAR), decodes SIPs into odometry and sonar, sends a
// PULSE keep-alive well inside the robot's 2 s watchdog, and reconnects after a silent link.
// Odometry stays continuous across a reconnect: the first SIP of the new connection tells
// whether the robot restarted its counters on OPEN (a power-cycled or reset robot: the pose
// is rebased onto the last one) or kept them (the counters continue). A robot still open from
// an earlier session (it streams SIPs instead of echoing SYNC0) is closed and synchronised
// again.
//
// Faults: when no SIP arrived for hold_after_s the driver holds the robot (sends STOP, refuses
// motion: connected() is false) until SIPs resume; after link_timeout_s it resynchronises. A
// write the device does not take within write_deadline_s (a wedged USB adapter) and a device
// that broke (unplugged) are the same link loss, not errors of the call that wrote: the driver
// resynchronises, reopening a broken device every sync_retry_s until it is back. Only a broken
// link that cannot be reopened (a socket) is returned as an error. While the link is lost
// (LostSince()), odometry and sonar reads fail with kTimeout and velocity commands with
// kProtocol; the caller decides how long to wait.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/robot/byte_link.h"
#include "floornav/robot/p2os_protocol.h"
#include "floornav/robot/robot_base.h"

namespace floornav::robot {

struct P2osOptions {
  std::string profile;             // empty: use the subclass the robot announces in SYNC2
  double sync_retry_s = 0.3;       // resend a SYNC packet when unanswered this long
  double keepalive_s = 0.5;        // PULSE when no command was sent this long
  double hold_after_s = 0.3;       // no SIP this long: STOP, and no motion until SIPs resume
  double link_timeout_s = 1.0;     // no SIP this long while connected: resynchronise
  double write_deadline_s = 0.05;  // a write not taken this long is a lost link
  double max_linear_mps = 0.75;    // commands are clamped to these
  double max_angular_radps = 1.75;
  double sonar_max_range_m = 5.0;
  bool enable_sonar = true;
  // Ask for GYROpac packets (a robot without the gyro ignores it). Off by default: they come
  // after every SIP, and SIPs with 16 sonars already nearly fill a 9600-baud link
  // (docs/real-robot.md gives the load).
  bool enable_gyro = false;
};

template <class V>
void VisitFields(P2osOptions& o, V& v) {
  v("profile", o.profile);
  v("sync_retry_s", o.sync_retry_s);
  v("keepalive_s", o.keepalive_s);
  v("hold_after_s", o.hold_after_s);
  v("link_timeout_s", o.link_timeout_s);
  v("write_deadline_s", o.write_deadline_s);
  v("max_linear_mps", o.max_linear_mps);
  v("max_angular_radps", o.max_angular_radps);
  v("sonar_max_range_m", o.sonar_max_range_m);
  v("enable_sonar", o.enable_sonar);
  v("enable_gyro", o.enable_gyro);
}

struct P2osStats {
  int connections = 0;  // completed handshakes (1 + reconnects)
  int sips = 0;
  int bad_checksums = 0;
  int skipped_bytes = 0;
  int closes_of_stale_session = 0;
  long long bytes_received = 0;
  long long bytes_sent = 0;
  long long packets = 0;         // packets with a good checksum, of any type
  long long sonar_readings = 0;  // sonar ranges received in SIPs
  int resyncs = 0;               // handshakes restarted after the link went silent
  int odometry_rebases = 0;      // reconnects after which the robot had restarted its counters
  int checksum_storms = 0;       // seconds with at least as many bad checksums as good packets
  int holds = 0;                 // SIP gaps longer than hold_after_s on a live link (STOP sent)
  int write_timeouts = 0;        // writes the device did not take within write_deadline_s
  int link_breaks = 0;           // reads or writes that found the device broken
  int reopens = 0;               // broken devices opened again
  long long gyro_readings = 0;   // yaw-rate readings received in GYROpac packets
};

class P2osRobot final : public RobotBase {
 public:
  // `clock` must outlive the driver.
  P2osRobot(std::unique_ptr<ByteLink> link, const Clock& clock, P2osOptions options = {});
  ~P2osRobot() override;

  // Reads and answers what arrived, sends keep-alives, detects a lost link. Call every cycle.
  Expected<void> Service();
  // Services until connected or `timeout` passes; `between` runs after each service (sleep on
  // hardware; advance the emulator and the manual clock in simulation).
  Expected<void> Connect(Duration timeout, const std::function<void()>& between);
  // SIPs arrive and motion may be commanded (false while holding or resynchronising).
  bool connected() const {
    return state_ == State::kConnected && sips_this_connection_ > 0 && !lost_since_;
  }
  // While a link that was up is held or lost and the driver resynchronises: the time of the
  // last SIP.
  std::optional<Timestamp> LostSince() const { return lost_since_; }
  // Why no SIP arrives (for error messages): nothing at all, bytes that are no packets (a wrong
  // baud rate), or a storm of bad checksums; each with what to check.
  std::string DiagnoseSilence() const;
  const p2os::RobotIdentity& identity() const { return identity_; }
  const P2osStats& stats() const;
  // Received bytes held for an incomplete packet (bounded by the packet parser).
  std::size_t buffered_bytes() const { return parser_.buffered(); }
  // Asks the robot for its configuration packet (CONFIG); config() holds the answer once one
  // arrived (while connected).
  Expected<void> RequestConfig();
  const std::optional<p2os::RobotConfig>& config() const { return config_; }
  // The last SIP decoded (battery, flags), none before the first.
  const std::optional<p2os::Sip>& last_sip() const { return last_sip_decoded_; }

  Expected<void> SetVelocity(double linear_mps, double angular_radps) override;
  Expected<void> Stop() override;
  Expected<Odometry> ReadOdometry() override;
  Expected<SonarScan> ReadSonar() override;
  const std::vector<SonarTransducer>& SonarLayout() const override { return layout_; }

 private:
  enum class State { kSync0, kSync1, kSync2, kClosingStale, kConnected };
  // Writes one packet. A link loss (write deadline, broken device) is handled here and not
  // returned; only a failure the driver cannot ride through is.
  Expected<void> Send(const std::vector<std::uint8_t>& packet);
  // The link failed with `error`: a lost link to resynchronise, or (returned) one that is gone.
  Expected<void> LinkFailed(const Error& error);
  // A link that was up is lost since `last_heard`: odometry continuity is kept for the next SIP.
  void MarkLost(Timestamp last_heard);
  Expected<void> TryReopen(Timestamp now);
  Expected<void> StartSync();
  Expected<void> HandlePacket(const std::vector<std::uint8_t>& payload);
  Expected<void> HandleSip(const std::vector<std::uint8_t>& payload);
  void HandleGyro(const std::vector<std::uint8_t>& payload);
  Expected<void> FinishHandshake(const std::vector<std::uint8_t>& payload);
  void SetProfile(const p2os::RobotProfile& profile);
  void UpdateOdometry(const p2os::Sip& sip);
  void NoteSilence(Timestamp last_heard);
  void WatchChecksums(Timestamp now);

  std::unique_ptr<ByteLink> link_;
  const Clock& clock_;
  P2osOptions options_;
  State state_ = State::kSync0;
  p2os::PacketParser parser_;
  p2os::RobotIdentity identity_;
  p2os::RobotProfile profile_;
  p2os::OdometryUnwrapper unwrapper_{profile_};
  std::vector<SonarTransducer> layout_;
  mutable P2osStats stats_;
  Timestamp last_sent_{0};
  Timestamp last_sync_sent_{0};
  Timestamp last_sip_{0};
  Timestamp state_since_{0};
  int sips_this_connection_ = 0;
  Pose2 T_odom_connection_;  // keeps odometry continuous across reconnects
  Pose2 T_connection_base_;  // the robot's own odometry in this connection
  double linear_mps_ = 0;
  double angular_radps_ = 0;
  std::vector<double> ranges_m_;
  std::optional<Timestamp> lost_since_;
  bool reconnecting_ = false;  // the next SIP is the first after a reconnect
  std::optional<p2os::RobotConfig> config_;
  std::optional<p2os::Sip> last_sip_decoded_;
  // The gyro, once a GYROpac arrived: its integrated heading and last rate.
  std::optional<double> gyro_yaw_rad_;
  double gyro_rate_radps_ = 0;
  bool broken_ = false;          // the device broke; Service() reopens it every sync_retry_s
  bool writes_failing_ = false;  // the last write missed its deadline
  Timestamp last_reopen_{0};     // the last reopen attempt
  std::string last_failure_;     // the last link failure, for DiagnoseSilence()
  int link_failures_at_last_packet_ = 0;
  // Counters at the last good packet: what arrived since tells why the link is silent.
  long long bytes_at_last_packet_ = 0;
  int bad_checksums_at_last_packet_ = 0;
  // The checksum watch's window: its start and the counters then.
  Timestamp window_start_{0};
  int window_bad_checksums_ = 0;
  long long window_packets_ = 0;
};

}  // namespace floornav::robot
