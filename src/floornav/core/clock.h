// Time is injected: algorithms take timestamps, the runner owns a Clock. SteadyClock on a
// robot, ManualClock in tests and in the simulator (which runs faster than real time).
#pragma once

#include <chrono>

namespace floornav {

using Duration = std::chrono::nanoseconds;
// Time since an arbitrary epoch of the clock that produced it.
using Timestamp = std::chrono::nanoseconds;

inline double ToSeconds(Duration d) { return std::chrono::duration<double>(d).count(); }
inline Duration FromSeconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Timestamp Now() const = 0;
};

class SteadyClock final : public Clock {
 public:
  Timestamp Now() const override {
    return std::chrono::duration_cast<Duration>(
        std::chrono::steady_clock::now().time_since_epoch());
  }
};

class ManualClock final : public Clock {
 public:
  explicit ManualClock(Timestamp start = Timestamp{0}) : now_(start) {}
  Timestamp Now() const override { return now_; }
  void Advance(Duration d) { now_ += d; }
  void Set(Timestamp t) { now_ = t; }

 private:
  Timestamp now_;
};

}  // namespace floornav
