// The serial fault soak: the real P2OS driver against the emulator for at least 100,000 packets
// on one injected clock, with seeded random faults on the byte stream in both directions
// (garbage, bad checksums, split and merged reads, dropped and duplicated packets) and link
// events (silence, the port vanishing and returning, a wedged adapter). It checks that the
// driver's buffers stay bounded, that motion is refused within 0.5 s of losing the link and the
// robot stops, that the driver reconnects when the link returns, and that its counters match
// the faults injected. FLOORNAV_SOAK_PACKETS sets a longer run.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <functional>
#include <random>
#include <span>

#include "floornav/core/check.h"
#include "floornav/core/log.h"
#include "floornav/robot/p2os_protocol.h"
#include "floornav/robot/p2os_robot.h"
#include "floornav/robot/testing/exact_base.h"
#include "floornav/robot/testing/memory_link.h"
#include "floornav/sim/p2os_emulator.h"

namespace floornav::sim {
namespace {

namespace p2os = robot::p2os;

// What one direction's fault injector did.
struct WireCounts {
  long long packets = 0;    // packets the writer wrote
  long long delivered = 0;  // intact copies put on the wire (duplicates count twice)
  long long dropped = 0;
  long long duplicated = 0;
  long long corrupted = 0;  // sent with a bad checksum
  long long garbage_bursts = 0;
  long long garbage_bytes = 0;
  long long silenced = 0;           // lost to a silent link
  long long motion_commands = 0;    // VEL or RVEL with a non-zero argument
  long long motion_while_lost = 0;  // ...written while the writer's link was lost
};

// Damages one direction of the stream packet by packet. Writers write whole packets, so the
// clean stream is framed here; each packet is dropped, corrupted, duplicated or preceded by
// garbage with probability `p` each. Garbage bytes are below 0xF0, so they never form a header
// and the reader's counters can be checked exactly.
class WireFaults {
 public:
  WireFaults(std::uint64_t seed, double p) : rng_(seed), p_(p) {}

  void Inject(std::span<const std::uint8_t> bytes, std::deque<std::uint8_t>& wire) {
    std::size_t pos = 0;
    while (pos < bytes.size()) {
      FLOORNAV_CHECK(pos + 3 <= bytes.size() && bytes[pos] == p2os::kHeader0 &&
                     bytes[pos + 1] == p2os::kHeader1);
      const std::size_t size = 3 + bytes[pos + 2];
      FLOORNAV_CHECK(pos + size <= bytes.size());
      Packet(bytes.subspan(pos, size), wire);
      pos += size;
    }
  }
  void set_silent(bool silent) { silent_ = silent; }
  // Whether the writer considers its link lost when it writes.
  void set_lost_probe(std::function<bool()> lost) { lost_ = std::move(lost); }
  const WireCounts& counts() const { return counts_; }

 private:
  void Packet(std::span<const std::uint8_t> packet, std::deque<std::uint8_t>& wire) {
    ++counts_.packets;
    CountMotion(packet);
    if (silent_) {
      ++counts_.silenced;
      return;
    }
    const double u = std::uniform_real_distribution<double>(0, 1)(rng_);
    if (u < p_) {
      ++counts_.dropped;
      return;
    }
    if (u < 2 * p_) {
      ++counts_.corrupted;
      wire.insert(wire.end(), packet.begin(), packet.end());
      wire.back() ^= 0x01;  // the checksum's low byte
      return;
    }
    int copies = 1;
    if (u < 3 * p_) {
      ++counts_.duplicated;
      copies = 2;
    } else if (u < 4 * p_) {
      const int n = 1 + static_cast<int>(rng_() % 24);
      ++counts_.garbage_bursts;
      counts_.garbage_bytes += n;
      for (int i = 0; i < n; ++i) wire.push_back(static_cast<std::uint8_t>(rng_() % 0xF0));
    }
    for (int i = 0; i < copies; ++i) wire.insert(wire.end(), packet.begin(), packet.end());
    counts_.delivered += copies;
  }
  void CountMotion(std::span<const std::uint8_t> packet) {
    auto command = p2os::DecodeCommand(packet.subspan(3, packet.size() - 5));
    if (!command) return;
    const auto number = static_cast<p2os::Command>(command->number);
    if ((number == p2os::Command::kVel || number == p2os::Command::kRvel) &&
        command->int_argument.value_or(0) != 0) {
      ++counts_.motion_commands;
      if (lost_ && lost_()) ++counts_.motion_while_lost;
    }
  }

  std::mt19937_64 rng_;
  double p_;
  bool silent_ = false;
  std::function<bool()> lost_;
  WireCounts counts_;
};

enum class LinkEvent { kSilence, kVanish, kWedge };

struct SoakFigures {
  int events[3] = {0, 0, 0};
  int reconnects = 0;
  int watchdog_checks = 0;  // long events after which the robot was checked at rest
  double max_stop_latency_s = 0;
  double max_reconnect_s = 0;
  std::size_t max_driver_buffer = 0;
  std::size_t max_wire_bytes = 0;
  std::size_t max_emulator_queue = 0;
  double simulated_s = 0;
};

long long SoakPackets() {
  const char* env = std::getenv("FLOORNAV_SOAK_PACKETS");
  return env ? std::max(100000LL, std::atoll(env)) : 100000LL;
}

TEST(P2osSoakTest, TheDriverRidesThroughRandomSerialFaults) {
  spdlog::set_level(spdlog::level::err);  // thousands of expected link warnings
  const auto wall_start = std::chrono::steady_clock::now();
  std::mt19937_64 rng(20261224);
  ManualClock clock;
  robot::testing::ExactBase base;
  auto [driver_link, robot_link] = robot::testing::MakeMemoryLinkPair();
  robot::testing::MemoryLink& driver_end = *driver_link;
  robot::testing::MemoryLink& robot_end = *robot_link;
  WireFaults to_driver(rng(), 0.01), to_robot(rng(), 0.01);
  driver_end.set_filter([&](auto bytes, auto& wire) { to_driver.Inject(bytes, wire); });
  robot_end.set_filter([&](auto bytes, auto& wire) { to_robot.Inject(bytes, wire); });
  // A third of the reads take all there is (several packets when the driver was serviced late:
  // merged reads), a third a random part (split reads), a third nothing yet (the rest of a
  // packet arrives at a later service).
  auto split = [&rng](std::size_t n) -> std::size_t {
    switch (rng() % 3) {
      case 0:
        return n;
      case 1:
        return 1 + rng() % n;
      default:
        return 0;
    }
  };
  driver_end.set_read_size(split);
  robot_end.set_read_size(split);
  P2osEmulatorOptions robot_options;
  P2osEmulator emulator(base, robot_options);
  robot::P2osRobot driver(std::move(driver_link), clock);
  to_robot.set_lost_probe([&driver] { return driver.LostSince().has_value(); });

  constexpr double kDt = 0.01;
  long long tick = 0;
  auto now_s = [&] { return tick * kDt; };
  auto step = [&] {
    ++tick;
    clock.Advance(FromSeconds(kDt));
    base.Step(kDt);
    FLOORNAV_CHECK(emulator.Service(clock.Now(), robot_end).has_value());
  };
  ASSERT_TRUE(driver.Connect(FromSeconds(30), step));

  SoakFigures f;
  LinkEvent event = LinkEvent::kSilence;
  bool in_event = false;
  double event_start = 0, event_end = 0, next_event = 5.0;
  bool awaiting_stop = false, awaiting_reconnect = false, watchdog_checked = false;
  long long next_service = tick, next_control = tick;
  const long long target = SoakPackets();
  auto set_event = [&](LinkEvent kind, bool on) {
    switch (kind) {
      case LinkEvent::kSilence:
        to_driver.set_silent(on);
        to_robot.set_silent(on);
        break;
      case LinkEvent::kVanish:
        driver_end.set_vanished(on);
        break;
      case LinkEvent::kWedge:
        driver_end.set_wedged(on);
        break;
    }
  };
  while (to_driver.counts().packets + to_robot.counts().packets < target) {
    step();
    const double t = now_s();
    // Events start between reads (nothing waiting for the driver): what a vanishing port would
    // discard is then nothing, and the counters below can be matched exactly.
    if (!in_event && !awaiting_reconnect && t >= next_event && driver_end.pending() == 0) {
      event = static_cast<LinkEvent>(rng() % 3);
      in_event = true;
      event_start = t;
      event_end = t + std::uniform_real_distribution<double>(0.5, 3.5)(rng);
      ++f.events[static_cast<int>(event)];
      set_event(event, true);
      awaiting_stop = true;
      watchdog_checked = false;
    } else if (in_event && t >= event_end) {
      set_event(event, false);
      in_event = false;
      awaiting_reconnect = true;
    }
    if (tick >= next_service) {
      ASSERT_TRUE(driver.Service()) << "at " << t << " s";
      next_service = tick + 1 + static_cast<long long>(rng() % 4);
    }
    if (tick >= next_control) {  // the 10 Hz control loop of a mission
      if (driver.connected()) {
        ASSERT_TRUE(driver.SetVelocity(0.3, 0.4 * std::sin(0.05 * t))) << "at " << t << " s";
      } else {
        ASSERT_TRUE(driver.Stop());
      }
      next_control = tick + 10;
    }
    if (awaiting_stop && !driver.connected()) {
      f.max_stop_latency_s = std::max(f.max_stop_latency_s, t - event_start);
      awaiting_stop = false;
    }
    if (in_event && !watchdog_checked && t >= event_start + robot_options.watchdog_s + 0.2) {
      EXPECT_EQ(base.v(), 0.0) << "the robot still drives " << t - event_start
                               << " s into a lost link";
      EXPECT_EQ(base.w(), 0.0);
      watchdog_checked = true;
      ++f.watchdog_checks;
    }
    if (awaiting_reconnect && driver.connected()) {
      f.max_reconnect_s = std::max(f.max_reconnect_s, t - event_end);
      ++f.reconnects;
      awaiting_reconnect = false;
      next_event = t + 2.0 + std::exponential_distribution<double>(1.0 / 10.0)(rng);
    }
    ASSERT_FALSE(awaiting_reconnect && t - event_end > 5.0)
        << "no reconnection 5 s after the link returned at " << event_end << " s";
    f.max_driver_buffer = std::max(f.max_driver_buffer, driver.buffered_bytes());
    f.max_wire_bytes = std::max({f.max_wire_bytes, driver_end.pending(), robot_end.pending()});
    f.max_emulator_queue = std::max(f.max_emulator_queue, emulator.queued_bytes());
  }
  // Let both ends read what is still on the wire, so that every packet delivered was read.
  for (int i = 0; i < 100 && (driver_end.pending() > 0 || robot_end.pending() > 0); ++i) {
    FLOORNAV_CHECK(emulator.Service(clock.Now(), robot_end).has_value());
    ASSERT_TRUE(driver.Service());
  }
  ASSERT_EQ(driver_end.pending() + robot_end.pending(), 0u);
  f.simulated_s = now_s();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // Motion is refused within 0.5 s of a link loss, and it always comes back.
  EXPECT_LE(f.max_stop_latency_s, 0.5);
  EXPECT_LE(f.max_reconnect_s, 3.0);
  const int events = f.events[0] + f.events[1] + f.events[2];
  EXPECT_GE(events, 50);
  EXPECT_GE(f.reconnects, events - 1);  // the last one may still be recovering
  EXPECT_GT(f.watchdog_checks, 0);
  // Nothing but STOP went out while the link was lost.
  EXPECT_GT(to_robot.counts().motion_commands, 0);
  EXPECT_EQ(to_robot.counts().motion_while_lost, 0);
  // Bounded memory: the parser holds at most its cap plus one read; the wire at most a few
  // packets; the emulator's queue at most one SIP and a reply.
  EXPECT_LE(f.max_driver_buffer, 4096u + 512u);
  EXPECT_LE(f.max_wire_bytes, 2048u);
  EXPECT_LE(f.max_emulator_queue, 1024u);

  // Counters match the faults. Every intact packet put on the wire was decoded (none was lost
  // to a false header); bad checksums are at least the corrupted packets (a damaged packet's
  // payload may hold a false header, which fails its checksum too).
  const robot::P2osStats& s = driver.stats();
  const P2osEmulatorStats& e = emulator.stats();
  EXPECT_EQ(s.packets, to_driver.counts().delivered);
  EXPECT_EQ(e.commands, to_robot.counts().delivered);
  EXPECT_GE(s.bad_checksums, to_driver.counts().corrupted);
  EXPECT_LE(s.bad_checksums, to_driver.counts().corrupted * 11 / 10 + 5);
  EXPECT_GE(e.bad_checksums_received, to_robot.counts().corrupted);
  EXPECT_LE(e.bad_checksums_received, to_robot.counts().corrupted * 11 / 10 + 5);
  EXPECT_GE(s.skipped_bytes, to_driver.counts().garbage_bytes);
  EXPECT_EQ(s.link_breaks, f.events[static_cast<int>(LinkEvent::kVanish)]);
  EXPECT_EQ(s.reopens, f.events[static_cast<int>(LinkEvent::kVanish)]);
  EXPECT_GE(s.write_timeouts, f.events[static_cast<int>(LinkEvent::kWedge)]);
  EXPECT_GE(s.holds, f.events[static_cast<int>(LinkEvent::kSilence)]);
  EXPECT_EQ(s.connections, 1);  // the robot kept its session through every outage

  std::printf(
      "p2os soak: %lld packets (%lld to the driver, %lld to the robot) in %.0f s simulated, "
      "%.2f s wall (%.0f packets/s, %.0fx real time)\n"
      "  faults to driver: %lld dropped, %lld duplicated, %lld corrupted, %lld garbage bursts "
      "(%lld bytes), %lld silenced\n"
      "  faults to robot:  %lld dropped, %lld duplicated, %lld corrupted, %lld garbage bursts "
      "(%lld bytes), %lld silenced\n"
      "  link events: %d silences, %d vanished ports, %d wedged adapters; %d reconnects "
      "(max %.2f s after the link returned); stop latency max %.2f s; %d watchdog checks\n"
      "  driver: %d holds, %d resyncs, %d write timeouts, %d link breaks, %d reopens, %d bad "
      "checksums, %d skipped bytes; buffers max: parser %zu, wire %zu, emulator %zu bytes\n",
      to_driver.counts().packets + to_robot.counts().packets, to_driver.counts().packets,
      to_robot.counts().packets, f.simulated_s, wall_s,
      (to_driver.counts().packets + to_robot.counts().packets) / wall_s, f.simulated_s / wall_s,
      to_driver.counts().dropped, to_driver.counts().duplicated, to_driver.counts().corrupted,
      to_driver.counts().garbage_bursts, to_driver.counts().garbage_bytes,
      to_driver.counts().silenced, to_robot.counts().dropped, to_robot.counts().duplicated,
      to_robot.counts().corrupted, to_robot.counts().garbage_bursts,
      to_robot.counts().garbage_bytes, to_robot.counts().silenced, f.events[0], f.events[1],
      f.events[2], f.reconnects, f.max_reconnect_s, f.max_stop_latency_s, f.watchdog_checks,
      s.holds, s.resyncs, s.write_timeouts, s.link_breaks, s.reopens, s.bad_checksums,
      s.skipped_bytes, f.max_driver_buffer, f.max_wire_bytes, f.max_emulator_queue);
}

}  // namespace
}  // namespace floornav::sim
