// Recovery (DESIGN §5): what a robot that makes no progress, or that a block does not let
// through, does before it plans again: back off, then turn in place to look around. Each step is
// time-limited; more than max_consecutive recoveries without progress fail the goal. The
// navigator decides when to start one and what follows; this part drives the steps.
#pragma once

#include <functional>

#include "floornav/core/clock.h"
#include "floornav/core/error.h"
#include "floornav/core/geometry.h"
#include "floornav/nav/types.h"

namespace floornav::nav {

struct RecoveryOptions {
  double stuck_window_s = 12.0;     // no progress for this long -> recovery
  double stuck_progress_m = 0.2;    // progress = the remaining distance shrinking by this much
  double back_off_m = 0.25;         // first recovery step: drive backwards this far ...
  double back_off_mps = 0.12;       // ... at this speed
  double look_around_rad = 6.2832;  // second step: turn in place this much ...
  double look_around_radps = 0.7;   // ... at this rate
  double step_timeout_s = 12.0;     // each step ends after this long whatever happened
  int max_consecutive = 4;          // recoveries without progress before the goal fails
};
Expected<void> Validate(const RecoveryOptions& o);

template <class V>
void VisitFields(RecoveryOptions& o, V& v) {
  v("stuck_window_s", o.stuck_window_s);
  v("stuck_progress_m", o.stuck_progress_m);
  v("back_off_m", o.back_off_m);
  v("back_off_mps", o.back_off_mps);
  v("look_around_rad", o.look_around_rad);
  v("look_around_radps", o.look_around_radps);
  v("step_timeout_s", o.step_timeout_s);
  v("max_consecutive", o.max_consecutive);
}

enum class RecoveryStep { kBackOff, kLookAround };

// What one recovery cycle asks for.
struct RecoveryOutput {
  VelocityCommand command;
  bool finished = false;         // the recovery is over: return to the mode it interrupted
  const char* status = nullptr;  // the operator's line for this cycle (nullptr: unchanged)
};

class Recovery {
 public:
  explicit Recovery(const RecoveryOptions& options) : options_(options) {}

  // Counts one more recovery and starts it at `step`. False (nothing started) when that makes
  // more than max_consecutive recoveries since the last progress.
  bool Start(RecoveryStep step, Timestamp now, const Pose2& T_odom_base);
  // The recovery just started ends after its back-off (a block: back off and replan).
  void SetBackOffOnly() { back_off_only_ = true; }
  // Progress was made: the count of consecutive recoveries restarts.
  void ResetCount() { consecutive_ = 0; }
  int consecutive() const { return consecutive_; }
  // The odometry turned by `rad` (absolute) this cycle.
  void AddTurn(double rad) { turned_ += rad; }
  // The current step's clock restarts (after a pause).
  void RestartStep(Timestamp now) { step_start_ = now; }
  RecoveryStep step() const { return step_; }
  VelocityCommand BackOffCommand() const { return {-options_.back_off_mps, 0.0}; }

  // One cycle. `rear_blocked`: the sonar finds the rear too close to back off; `back_blocked`
  // (called only when nothing else ends the back-off): the sweep guard refuses backing off.
  RecoveryOutput Step(Timestamp now, const Pose2& T_odom_base, bool rear_blocked,
                      const std::function<bool()>& back_blocked);

 private:
  RecoveryOutput BackOffStep(Timestamp now, const Pose2& T_odom_base, bool rear_blocked,
                             const std::function<bool()>& back_blocked);

  RecoveryOptions options_;
  int consecutive_ = 0;
  RecoveryStep step_ = RecoveryStep::kBackOff;
  Timestamp step_start_{0};
  Pose2 start_odom_;
  double turned_ = 0.0;
  bool back_off_only_ = false;
};

}  // namespace floornav::nav
