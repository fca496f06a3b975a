#include "floornav/nav/safety_governor.h"

#include <cmath>
#include <utility>

namespace floornav::nav {

SafetyGovernor::SafetyGovernor(const SafetyOptions& options,
                               std::vector<robot::SonarTransducer> layout)
    : options_(options), layout_(std::move(layout)), echo_memory_(options) {}

void SafetyGovernor::OnScan(const robot::SonarScan& scan, const Pose2& T_odom_base, Timestamp now) {
  assessment_ = AssessScan(scan, layout_, options_);
  scan_time_ = now;
  have_scan_ = true;
  if (options_.echo_memory_s > 0) echo_memory_.Add(scan, layout_, T_odom_base, ToSeconds(now));
}

void SafetyGovernor::ExpireScan(Timestamp now) {
  if (have_scan_ && ToSeconds(now - scan_time_) > options_.max_scan_age_s) {
    assessment_ = {};
    have_scan_ = false;
  }
}

bool SafetyGovernor::FrontCloserThan(double distance_m) const {
  return have_scan_ && assessment_.front_clearance_m < distance_m;
}

// Keeps the front echoes of the last mover_window_s: the odometry pose and the clearance.
// Only while the base is nearly still or creeping (an escape move, a back-off): a scan is a
// little older than the odometry, and at cruise speed or in a fast turn that lag alone moves
// a wall's echo by several centimetres.
void SafetyGovernor::RecordFrontEcho(Timestamp now, const Pose2& T_odom_base, double linear_mps,
                                     double angular_radps) {
  while (!front_echoes_.empty() &&
         ToSeconds(now - front_echoes_.front().time) > options_.mover_window_s)
    front_echoes_.pop_front();
  constexpr double kCreepMps = 0.15, kCreepRadps = 0.3;
  if (!have_scan_ || !(assessment_.front_clearance_m <= options_.slow_distance_m)) return;
  if (std::abs(linear_mps) > kCreepMps || std::abs(angular_radps) > kCreepRadps) return;
  front_echoes_.push_back({now, T_odom_base, assessment_.front_clearance_m});
}

// True when the nearest echo ahead has come more than mover_shift_m towards the robot's rear
// along the heading within the window: a person walking in, or following the robot as it
// backs away (a wall the robot backs away from stays put). Only echoes taken at nearly the
// same heading are compared, so that a turn sweeping the beams along a wall is not motion.
bool SafetyGovernor::MoverAhead() const {
  constexpr double kSameHeadingRad = 0.05;
  if (front_echoes_.size() < 2) return false;
  const FrontEcho& latest = front_echoes_.back();
  const double c = std::cos(latest.T_odom_base.yaw_rad), s = std::sin(latest.T_odom_base.yaw_rad);
  auto along = [&](const FrontEcho& e) {
    const Point2 p = e.T_odom_base.translation();
    return c * p.x + s * p.y + e.clearance_m;
  };
  for (const FrontEcho& e : front_echoes_) {
    const double turned = AngleDifference(e.T_odom_base.yaw_rad, latest.T_odom_base.yaw_rad);
    if (std::abs(turned) > kSameHeadingRad) continue;
    if (along(e) - along(latest) > options_.mover_shift_m) return true;
  }
  return false;
}

// Once a block: again only after the front has been clear for a second or a wait ended with
// it clear.
bool SafetyGovernor::MayGiveWay() const {
  return !gave_way_ && options_.give_way_s > 0 && MoverAhead();
}

void SafetyGovernor::StartGiveWay(Timestamp now) {
  gave_way_ = true;
  give_way_until_ = now + FromSeconds(options_.give_way_s);
}

void SafetyGovernor::CancelGiveWay() {
  give_way_until_.reset();
  gave_way_ = false;
}

// The wait ends when the time is up, the front clears or the mode stops driving, and then
// restarts the block's wait (the mark and the back-off come after it).
GiveWayState SafetyGovernor::UpdateGiveWay(Timestamp now, bool driving) {
  if (!give_way_until_) return GiveWayState::kNone;
  const bool clear = !have_scan_ || assessment_.front_clearance_m > options_.stop_distance_m;
  if (now >= *give_way_until_ || clear || !driving) {
    give_way_until_.reset();
    // What moved has moved off: a new block is a new reason to give way.
    if (clear) gave_way_ = false;
    blocked_since_ = now;
    return GiveWayState::kEnded;
  }
  return GiveWayState::kWaiting;
}

BlockStep SafetyGovernor::OnBlocked(Timestamp now, bool recovering) {
  last_front_blocked_ = now;
  const bool waited = blocked_ && ToSeconds(now - blocked_since_) > options_.blocked_wait_s;
  if (!blocked_) {
    blocked_ = true;
    blocked_since_ = now;
    marks_while_blocked_ = 0;
    return BlockStep::kFirstStop;
  }
  if (waited && !recovering && MayGiveWay()) return BlockStep::kGiveWay;
  if (!waited) return BlockStep::kWait;
  // The obstacle stays: mark it once; if marking changes nothing (the echo is an obstacle the
  // map already has, seen at a cone edge) or the robot is still blocked after that, back off.
  const bool first = marks_while_blocked_ == 0;
  ++marks_while_blocked_;
  blocked_since_ = now;  // another step after another wait
  return first ? BlockStep::kMark : BlockStep::kBackOff;
}

void SafetyGovernor::OnNotBlocked(Timestamp now, bool front_blocked) {
  // Clear for a second (sonar noise around the stop distance does not restart the wait).
  if (!front_blocked && ToSeconds(now - last_front_blocked_) > 1.0) {
    blocked_ = false;
    gave_way_ = false;
  }
}

bool SafetyGovernor::Stalled(Timestamp now, bool driving, double commanded_mps,
                             double measured_mps) {
  const double limit = options_.stall_time_s;
  const bool pushing = limit > 0 && driving && commanded_mps > 0.1 && std::abs(measured_mps) < 0.02;
  if (!pushing) {
    stall_since_.reset();
    return false;
  }
  if (!stall_since_) stall_since_ = now;
  if (ToSeconds(now - *stall_since_) < limit) return false;
  stall_since_.reset();
  return true;
}

std::vector<Point2> SafetyGovernor::BumperPoints() const {
  const double x = options_.robot_front_m + 0.03, h = options_.robot_half_width_m;
  return {{x, -h}, {x, -h / 2}, {x, 0.0}, {x, h / 2}, {x, h}};
}

std::vector<Point2> SafetyGovernor::SweepPoints(Timestamp now, const Pose2& T_odom_base,
                                                const Pose2& T_map_base,
                                                const LiveMap* live) const {
  std::vector<Point2> points;
  if (options_.echo_memory_s > 0)
    echo_memory_.AppendNear(T_odom_base, ToSeconds(now), points);
  else if (have_scan_)
    points = assessment_.near_points_base;
  if (live) live->AppendObstaclesNear(T_map_base, options_.sweep_range_m, points);
  return points;
}

bool SafetyGovernor::GuardBlocks(const VelocityCommand& cmd,
                                 const std::vector<Point2>& points) const {
  if (!guard_enabled()) return false;
  return SweepCollides(cmd, points, options_);
}

VelocityCommand SafetyGovernor::GuardSweep(const VelocityCommand& cmd, Timestamp now,
                                           const std::vector<Point2>& points) {
  auto clear = [&](const VelocityCommand& c) { return !SweepCollides(c, points, options_); };
  const double w = cmd.angular_radps;
  const bool pure_turn = std::abs(cmd.linear_mps) < 1e-9;
  if (pure_turn && guard_turn_ && now < guard_turn_until_ &&
      std::signbit(guard_turn_->angular_radps) != std::signbit(w) && clear(*guard_turn_))
    return *guard_turn_;
  const std::optional<Point2> hit = SweepHit(cmd, points, options_);
  if (!hit) return cmd;
  for (const VelocityCommand& c : GuardCandidates(cmd, *hit)) {
    if (!clear(c)) continue;
    if (c.linear_mps == 0.0 && std::signbit(c.angular_radps) != std::signbit(w)) {
      guard_turn_ = c;
      guard_turn_until_ = now + FromSeconds(3.0);
    }
    return c;
  }
  return {};
}

// The commands GuardSweep tries, in order, for `cmd` whose sweep hits `hit` (base_link).
std::vector<VelocityCommand> SafetyGovernor::GuardCandidates(const VelocityCommand& cmd,
                                                             Point2 hit) const {
  const SafetyOptions& so = options_;
  const double w = cmd.angular_radps;
  const bool pure_turn = std::abs(cmd.linear_mps) < 1e-9;
  std::vector<VelocityCommand> candidates;
  if (!pure_turn && w != 0.0) candidates.push_back({0.0, w});
  if (w == 0.0) return candidates;
  const VelocityCommand forward{so.escape_mps, 0.0}, backward{-so.escape_mps, 0.0};
  const bool front_free = !have_scan_ || assessment_.front_clearance_m > so.stop_distance_m;
  const bool rear_free = !have_scan_ || assessment_.rear_clearance_m > 0.5 * so.stop_distance_m;
  if (hit.x < 0.0) {
    if (front_free) candidates.push_back(forward);
    if (rear_free) candidates.push_back(backward);
  } else {
    if (rear_free) candidates.push_back(backward);
    if (front_free) candidates.push_back(forward);
  }
  candidates.push_back({0.0, -w});
  return candidates;
}

}  // namespace floornav::nav
