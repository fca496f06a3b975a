// The safety governor (DESIGN §5, SafetyOptions): what the sonar and the wheels say about the
// next command. It keeps the last sonar assessment, the echo memory and the recent front echoes;
// decides when a block has lasted (blocked_wait_s), when to give way to a mover ahead
// (give_way_s), when the wheels stall against what the sonar misses (stall_time_s), and replaces
// a turn whose swept footprint would hit an obstacle (the sweep guard). The navigator acts on
// its answers (marks, back-offs, status lines).
#pragma once

#include <deque>
#include <optional>
#include <vector>

#include "floornav/core/clock.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/live_map.h"
#include "floornav/nav/sonar_safety.h"
#include "floornav/nav/types.h"
#include "floornav/robot/robot_base.h"

namespace floornav::nav {

// What a cycle with the front blocked while driving asks the navigator to do.
enum class BlockStep {
  kWait,       // keep waiting (blocked_wait_s has not passed)
  kFirstStop,  // the block began this cycle
  kGiveWay,    // a mover ahead: stand still for it (StartGiveWay)
  kMark,       // the block lasted: mark the obstacle into the map and replan
  kBackOff,    // the block outlasted its mark: back off and replan
};

// Where a giving-way wait stands this cycle.
enum class GiveWayState {
  kNone,     // not giving way
  kWaiting,  // standing still for the mover
  kEnded,    // the wait ended this cycle (time up, front clear or no longer driving)
};

class SafetyGovernor {
 public:
  SafetyGovernor(const SafetyOptions& options, std::vector<robot::SonarTransducer> layout);

  const std::vector<robot::SonarTransducer>& layout() const { return layout_; }

  // --- the sonar ---
  // Assesses a scan taken at T_odom_base, `now`; remembers its echoes (echo_memory_s).
  void OnScan(const robot::SonarScan& scan, const Pose2& T_odom_base, Timestamp now);
  // Forgets an assessment older than max_scan_age_s.
  void ExpireScan(Timestamp now);
  // Forgets the remembered echoes (the robot was carried, or its pose set from outside).
  void ForgetEchoes() { echo_memory_.Clear(); }
  bool has_scan() const { return have_scan_; }
  // The last assessment (a clear one before any scan).
  const SafetyAssessment& assessment() const { return assessment_; }
  // Whether a scan puts the front closer than `distance_m`.
  bool FrontCloserThan(double distance_m) const;

  // --- blocks and giving way ---
  // Records the front echo of this cycle (only while the base is nearly still or creeping).
  void RecordFrontEcho(Timestamp now, const Pose2& T_odom_base, double linear_mps,
                       double angular_radps);
  // A mover ahead the robot has not given way to during this block.
  bool MayGiveWay() const;
  void StartGiveWay(Timestamp now);
  bool giving_way() const { return give_way_until_.has_value(); }
  // A new goal: no wait goes on, the next mover may be given way to.
  void CancelGiveWay();
  // Advances a giving-way wait; `driving`: the mode drives (kGoTo, kExplore, kReturnHome).
  GiveWayState UpdateGiveWay(Timestamp now, bool driving);
  // This cycle's front block while driving with forward motion wanted. `recovering`: the mode
  // is a recovery (no giving way, no back-off).
  BlockStep OnBlocked(Timestamp now, bool recovering);
  // The block outlasted its mark: the next block starts afresh.
  void EndBlock() { blocked_ = false; }
  // The front is held while giving way (no new block begins).
  void HoldFront(Timestamp now) { last_front_blocked_ = now; }
  // Not blocked this cycle: after a second clear the block and the give-way are over.
  void OnNotBlocked(Timestamp now, bool front_blocked);
  bool blocked() const { return blocked_; }

  // --- stalls ---
  // True when forward motion was commanded (`driving`, > 0.1 m/s) while the wheels did not
  // move for stall_time_s; the stall clock then restarts.
  bool Stalled(Timestamp now, bool driving, double commanded_mps, double measured_mps);
  // Five points across the bumper's width just ahead (base_link): where a stall touches.
  std::vector<Point2> BumperPoints() const;

  // --- the sweep guard ---
  // Obstacle points near the robot (base_link): sonar echoes (remembered or the last scan's),
  // and with `live` (localized) its obstacle cells and marks.
  std::vector<Point2> SweepPoints(Timestamp now, const Pose2& T_odom_base, const Pose2& T_map_base,
                                  const LiveMap* live) const;
  // Whether the guard refuses `cmd` against `points`.
  bool GuardBlocks(const VelocityCommand& cmd, const std::vector<Point2>& points) const;
  bool guard_enabled() const { return options_.enabled && options_.sweep_guard; }
  // `cmd`, or what the wheels get instead when its swept footprint would hit one of `points`:
  // for an arc, the turn in place; for a turn in place, a small move forward (the rear corner
  // hits) or back (a front corner hits) that frees the turn, else the opposite turn (kept for
  // a few seconds); else a stop.
  VelocityCommand GuardSweep(const VelocityCommand& cmd, Timestamp now,
                             const std::vector<Point2>& points);

 private:
  struct FrontEcho {
    Timestamp time;
    Pose2 T_odom_base;
    double clearance_m = 0.0;
  };

  bool MoverAhead() const;
  std::vector<VelocityCommand> GuardCandidates(const VelocityCommand& cmd, Point2 hit) const;

  SafetyOptions options_;
  std::vector<robot::SonarTransducer> layout_;
  SafetyAssessment assessment_;
  Timestamp scan_time_{0};
  bool have_scan_ = false;
  EchoMemory echo_memory_;
  std::deque<FrontEcho> front_echoes_;  // the last mover_window_s
  std::optional<Timestamp> give_way_until_;
  bool gave_way_ = false;  // during this block
  bool blocked_ = false;
  Timestamp blocked_since_{0};
  Timestamp last_front_blocked_{0};
  int marks_while_blocked_ = 0;
  std::optional<Timestamp> stall_since_;
  // An opposite turn chosen because the wanted one would hit, kept for a while (turning back
  // and forth at a wall would not get anywhere).
  std::optional<VelocityCommand> guard_turn_;
  Timestamp guard_turn_until_{0};
};

}  // namespace floornav::nav
