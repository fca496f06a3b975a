#include "floornav/core/stop_signals.h"

#include <unistd.h>

#include <string>

namespace floornav {

namespace {

// Written only by the handlers (and cleared by the constructor before they are installed).
volatile std::sig_atomic_t g_signal = 0;
volatile std::sig_atomic_t g_exit_on_second = 1;

extern "C" void OnStopSignal(int signal) {
  if (g_signal != 0 && g_exit_on_second) _exit(StopSignals::ExitCode(signal));
  g_signal = signal;
}

}  // namespace

StopSignals::StopSignals(SecondSignal second) {
  g_signal = 0;
  g_exit_on_second = second == SecondSignal::kExitAtOnce ? 1 : 0;
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // a write or a sleep in progress goes on; the loop stops after
  sigaction(SIGINT, &action, &previous_int_);
  sigaction(SIGTERM, &action, &previous_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
}

int StopSignals::Signal() { return g_signal; }

std::string StopSignals::Name(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "signal " + std::to_string(signal);
  }
}

}  // namespace floornav
