// Small value types shared by the navigator's parts: the velocity command and the modes.
#pragma once

#include <string_view>

namespace floornav::nav {

// A differential-drive command in base_link: forward speed and yaw rate (counter-clockwise).
struct VelocityCommand {
  double linear_mps = 0.0;
  double angular_radps = 0.0;
  friend bool operator==(const VelocityCommand&, const VelocityCommand&) = default;
};

enum class Mode {
  kIdle,        // no goal; stands still
  kGoTo,        // driving to the operator's goal
  kExplore,     // mapping: frontier targets, or the paper's unreachable goal
  kReturnHome,  // driving back to where the navigator started (or was last placed)
  kPaused,      // stopped by the operator; Resume() continues the previous mode
  kLocalizing,  // building a local map and matching it against the reference map
  kRecovering,  // a time-limited recovery (back off, look around) after being stuck
  kReached,     // the goal is reached (or exploration is complete)
  kFailed,      // gave up: the reason is in NavigatorState::status_text
};

std::string_view ToString(Mode mode);

}  // namespace floornav::nav
