// Per-cycle cost of the navigator without rendering (issue target: <= 5 ms median at 768x512):
// segmentation, integration, path checks and replanning when needed, following, sonar. The
// frames are rendered once, before timing, along a drive down the office corridor.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "floornav/nav/navigator.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::nav {
namespace {

struct Drive {
  std::vector<robot::Frame> frames;
  std::vector<Pose2> poses;
  std::vector<robot::SonarScan> scans;
  std::vector<robot::SonarTransducer> layout;
  camera::FloorCamera camera;
  Point2 goal;
};

const Drive& OfficeDrive() {
  static const Drive drive = [] {
    Drive d;
    sim::World world = sim::MakeOfficeWorld();
    sim::SimulatorOptions options;
    sim::Simulator simulator(world, options);
    d.camera = simulator.TrueCamera();
    d.layout = simulator.SonarLayout();
    const Pose2 start = simulator.TruePose();
    d.goal = start * Point2{6.0, 0.0};
    // 40 frames, 0.1 m apart, straight ahead from the start.
    for (int i = 0; i < 40; ++i) {
      const Pose2 pose = start * Pose2{0.1 * i, 0.0, 0.0};
      simulator.Teleport(pose);
      simulator.Step(FromSeconds(0.01));
      auto frame = simulator.Capture();
      d.frames.push_back(*frame);
      d.poses.push_back(Inverse(start) * pose);
      d.scans.push_back(*simulator.ReadSonar());
    }
    return d;
  }();
  return drive;
}

// Odometry and sonar of the recorded drive's step i, stamped at t seconds (no camera frame).
SensorInputs RecordedInputs(const Drive& d, std::size_t i, double t) {
  SensorInputs inputs;
  inputs.now = FromSeconds(t);
  inputs.odometry.T_odom_base = d.poses[i];
  inputs.sonar = d.scans[i];
  return inputs;
}

// Every cycle with a frame; state.range(0) = 1: the floor odometry on.
void BM_NavigatorCycle(benchmark::State& state) {
  const Drive& d = OfficeDrive();
  NavigatorOptions options;
  options.floor_odometry.enabled = state.range(0) != 0;
  Navigator nav(d.camera, options, d.layout);
  SensorInputs in;
  in.odometry.T_odom_base = d.poses[0];
  nav.Update(in);
  (void)nav.SetGoal(d.poses[0] * Point2{6.0, 0.0});
  std::size_t i = 0;
  double t = 0.0;
  // The stages' shares of the cycle (ms per cycle, from the navigator's own timings).
  double segment_ms = 0.0, floor_ms = 0.0, track_ms = 0.0, integrate_ms = 0.0;
  double floor_iterations = 0.0;
  for (auto _ : state) {
    t += 0.1;
    SensorInputs inputs = RecordedInputs(d, i, t);
    inputs.odometry.stamp = inputs.now;
    inputs.frame = d.frames[i];
    benchmark::DoNotOptimize(nav.Update(inputs));
    const NavigatorState st = nav.State();  // one copy per cycle
    segment_ms += st.timings.segment_ms;
    floor_ms += st.timings.floor_odometry_ms;
    track_ms += st.timings.track_ms;
    integrate_ms += st.timings.integrate_ms;
    floor_iterations += st.last_floor_motion.iterations;
    i = (i + 1) % d.frames.size();
  }
  const double cycles = std::max<double>(1.0, static_cast<double>(state.iterations()));
  state.counters["segment_ms"] = segment_ms / cycles;
  state.counters["floor_odometry_ms"] = floor_ms / cycles;
  state.counters["track_ms"] = track_ms / cycles;
  state.counters["integrate_ms"] = integrate_ms / cycles;
  state.counters["floor_odometry_iterations"] = floor_iterations / cycles;
  state.counters["plans"] = static_cast<double>(nav.State().timings.plans);
  state.counters["floor_odometry_accepted"] =
      static_cast<double>(nav.State().timings.floor_odometry_accepted);
}
BENCHMARK(BM_NavigatorCycle)
    ->Name("nav.cycle_768x512")
    ->ArgName("floor_odometry")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

// The cycle without a camera frame (odometry, sonar, follower): the cost between frames.
void BM_NavigatorCycleNoFrame(benchmark::State& state) {
  const Drive& d = OfficeDrive();
  Navigator nav(d.camera, NavigatorOptions{}, d.layout);
  SensorInputs in;
  nav.Update(in);
  (void)nav.SetGoal({6.0, 0.0});
  std::size_t i = 0;
  double t = 0.0;
  for (auto _ : state) {
    t += 0.1;
    benchmark::DoNotOptimize(nav.Update(RecordedInputs(d, i, t)));
    i = (i + 1) % d.frames.size();
  }
}
BENCHMARK(BM_NavigatorCycleNoFrame)->Name("nav.cycle_no_frame")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace floornav::nav
