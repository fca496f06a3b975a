// Ctrl-C (SIGINT) and `kill` (SIGTERM) as a request to stop a control loop cleanly. While a
// StopSignals lives, both signals only record which one arrived (an async-signal-safe store);
// the loop polls Requested() once a cycle, ends at the next cycle boundary and writes its
// outputs. With SecondSignal::kExitAtOnce a second signal while the first is pending ends the
// process at once (_exit) with ExitCode(signal), for a user who does not want to wait.
//
// One instance at a time (the handlers and the flag are process-wide); the destructor restores
// the handlers that were installed before.
#pragma once

#include <csignal>
#include <string_view>

namespace floornav {

class StopSignals {
 public:
  enum class SecondSignal {
    kExitAtOnce,  // a simulated run: nothing is lost that the autosave has not kept
    kSameAsFirst  // a real robot: the loop must still stop the motors
  };

  explicit StopSignals(SecondSignal second = SecondSignal::kExitAtOnce);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // A stop was asked for since this instance was made.
  static bool Requested() { return Signal() != 0; }
  // The signal that asked (SIGINT or SIGTERM), 0 when none.
  static int Signal();
  // "SIGINT", "SIGTERM" (or "signal N").
  static std::string Name(int signal);
  // The exit status of a run a signal stopped: 128 + the signal, as the shell reports a process
  // that signal ended (130 for SIGINT, 143 for SIGTERM).
  static int ExitCode(int signal) { return 128 + signal; }

 private:
  struct sigaction previous_int_ {};
  struct sigaction previous_term_ {};
};

}  // namespace floornav
