// The P2OS byte stream: the packet parser under any split of the bytes, every payload decoder,
// and the driver itself (handshake, SIPs, SYNC2 names, sonar) reading the stream from a link.
#include <cmath>
#include <deque>
#include <vector>

#include "floornav/core/check.h"
#include "floornav/core/clock.h"
#include "floornav/robot/p2os_protocol.h"
#include "floornav/robot/p2os_robot.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

using robot::p2os::PacketParser;

// The chunk sizes a serial read delivers: taken from the bytes themselves, so the fuzzer
// explores splits as well as contents.
std::vector<std::span<const std::uint8_t>> Chunks(std::span<const std::uint8_t> bytes) {
  std::vector<std::span<const std::uint8_t>> chunks;
  std::size_t pos = 0, k = 0;
  while (pos < bytes.size()) {
    const std::size_t n =
        std::min<std::size_t>(bytes.size() - pos, 1 + (bytes[k % bytes.size()] % 61));
    chunks.push_back(bytes.subspan(pos, n));
    pos += n;
    k += 7;
  }
  return chunks;
}

void DecodePayload(std::span<const std::uint8_t> payload, robot::p2os::OdometryUnwrapper& odom) {
  namespace p2os = robot::p2os;
  (void)p2os::DecodeCommand(payload);
  if (auto gyro = p2os::DecodeGyroPacket(payload)) {
    FLOORNAV_CHECK(payload.size() >= 2 + 3 * gyro->size());
    for (const auto& reading : *gyro)
      FLOORNAV_CHECK(std::isfinite(p2os::GyroRateRadps(reading, 1.0)));
  }
  if (auto id = p2os::DecodeSync2Reply(payload)) {
    FLOORNAV_CHECK(payload.size() >= 4);
  }
  if (!p2os::IsSip(payload)) return;
  auto sip = p2os::DecodeSip(payload);
  if (!sip) return;
  const Pose2 pose = odom.Update(*sip);
  FLOORNAV_CHECK(IsFinite(pose));
  // What the emulator encodes from a SIP decodes to the same fields.
  auto again = p2os::DecodeSip(p2os::EncodeSipPayload(*sip));
  FLOORNAV_CHECK(again.has_value());
  FLOORNAV_CHECK(again->x_raw == sip->x_raw && again->theta_raw == sip->theta_raw &&
                 again->sonar.size() == sip->sonar.size());
}

// A link that delivers the fuzz bytes in chunks and swallows whatever the driver writes. Its
// faults are taken from the bytes too: writes that miss their deadline, reads that find the
// device broken, reopens that fail while it is away.
class ReplayLink final : public robot::ByteLink {
 public:
  ReplayLink(std::vector<std::span<const std::uint8_t>> chunks, std::span<const std::uint8_t> all)
      : chunks_(chunks.begin(), chunks.end()), all_(all) {}
  Expected<void> Write(std::span<const std::uint8_t>) override {
    if (Fault(13, 11)) return MakeError(ErrorCode::kTimeout, "write did not complete");
    return {};
  }
  Expected<void> Reopen() override {
    if (Fault(7, 2)) return MakeError(ErrorCode::kNotFound, "no such serial device");
    return {};
  }
  Expected<std::size_t> Read(std::span<std::uint8_t> buffer, Duration) override {
    if (chunks_.empty()) return std::size_t{0};
    if (Fault(31, 29)) {
      chunks_.pop_front();  // what the broken device held is lost
      return MakeError(ErrorCode::kIo, "the device vanished");
    }
    const auto chunk = chunks_.front();
    const std::size_t n = std::min(chunk.size(), buffer.size());
    std::copy(chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n), buffer.begin());
    if (n == chunk.size()) {
      chunks_.pop_front();
    } else {
      chunks_.front() = chunk.subspan(n);
    }
    return n;
  }
  bool done() const { return chunks_.empty(); }

 private:
  // Whether this call (the next of a counter) fails: one in `one_in` bytes, picked by stride.
  bool Fault(std::size_t stride, int one_in) {
    if (all_.empty()) return false;
    return all_[(calls_++ * stride) % all_.size()] % one_in == 0;
  }

  std::deque<std::span<const std::uint8_t>> chunks_;
  std::span<const std::uint8_t> all_;
  std::size_t calls_ = 0;
};

}  // namespace

int FuzzP2osStream(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const auto chunks = Chunks(bytes);
  {
    PacketParser parser;
    robot::p2os::OdometryUnwrapper odom(robot::p2os::RobotProfile{});
    std::size_t payload_bytes = 0;
    for (const auto chunk : chunks) {
      for (const auto& payload : parser.Feed(chunk)) {
        FLOORNAV_CHECK(!payload.empty() && payload.size() <= robot::p2os::kMaxPayload);
        payload_bytes += payload.size() + 5;
        DecodePayload(payload, odom);
      }
    }
    FLOORNAV_CHECK(payload_bytes <= size);
    FLOORNAV_CHECK(parser.skipped_bytes() >= 0 && parser.bad_checksums() >= 0);
  }
  {
    ManualClock clock;
    auto link = std::make_unique<ReplayLink>(chunks, bytes);
    const ReplayLink* replay = link.get();
    robot::P2osRobot driver(std::move(link), clock);
    for (int cycle = 0; cycle < 4096 && !replay->done(); ++cycle) {
      clock.Advance(std::chrono::milliseconds(50));
      if (!driver.Service()) continue;
      // A held or lost link is never connected, and the parser's buffer stays bounded.
      FLOORNAV_CHECK(!(driver.connected() && driver.LostSince()));
      FLOORNAV_CHECK(driver.buffered_bytes() <= 4096 + 512);
      (void)driver.SetVelocity(0.3, 0.2);
      if (auto odometry = driver.ReadOdometry()) FLOORNAV_CHECK(IsFinite(odometry->T_odom_base));
      if (auto sonar = driver.ReadSonar()) {
        for (const double r : sonar->ranges_m) FLOORNAV_CHECK(std::isfinite(r));
      }
    }
  }
  return 0;
}

}  // namespace floornav::fuzz
