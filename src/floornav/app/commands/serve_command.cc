// floornav serve: runs the navigator (on the simulator by default) and serves the operator's
// web page and its API (docs/web.md) until Ctrl-C.
#include <csignal>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/app/web/live_session.h"
#include "floornav/app/web/server.h"
#include "floornav/app/web/web_dir.h"
#include "floornav/core/json_text.h"
#include "floornav/core/log.h"
#include "floornav/foxglove/bridge.h"
#include "floornav/mapping/map_io.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/world.h"

namespace floornav::app {
namespace {

struct ServeArgs {
  std::string world = "office";
  std::string robot = "sim";
  std::string reference_map;  // ROS map to relocalize against
  web::ServerOptions server;
  web::LiveSessionOptions session;
  double duration_s = 0.0;  // 0: until interrupted
  int foxglove_port = -1;   // -1: no Foxglove server; 0: any free port
  foxglove::BridgeOptions foxglove;
};

// The Foxglove server fed from the session's control loop (docs/foxglove.md): same bind
// address and token rule as the web page; a /goal from Foxglove is a click on the page.
Expected<std::unique_ptr<foxglove::FoxgloveBridge>> StartFoxglove(const ServeArgs& args,
                                                                  const sim::SimulatorOptions& sim,
                                                                  web::LiveSession& session) {
  const camera::FloorCamera camera = sim::TrueFloorCamera(sim.camera);
  auto info = foxglove::MakeCameraInfo(camera, sim::CameraMatrix(sim.camera.intrinsics));
  if (!info) return tl::unexpected(info.error());
  info->distortion = sim.camera.distortion;
  foxglove::WsServerOptions server;
  server.bind_address = args.server.bind_address;
  server.port = args.foxglove_port;
  server.token = args.server.token;
  std::vector<robot::SonarTransducer> sonar_layout;  // as the simulator builds it
  for (const Pose2& pose : sim.sonar.poses) sonar_layout.push_back({pose});
  auto bridge = foxglove::FoxgloveBridge::Start(
      args.foxglove, server, std::move(*info), std::move(sonar_layout),
      [&session](const Pose2& goal) {
        if (auto ok = session.SetGoal(goal.translation()); !ok) {
          spdlog::warn("Foxglove goal ({:.2f}, {:.2f}): {}", goal.x, goal.y, ok.error().ToString());
        }
      });
  if (!bridge) return tl::unexpected(bridge.error());
  // The map and the planner's layers are copied at the bridge's map rate, the rest every cycle.
  auto next_map_s = std::make_shared<double>(0.0);
  session.SetCycleObserver([b = bridge->get(), next_map_s, rate = args.foxglove.map_rate_hz](
                               const web::LiveSession::CycleView& v) {
    const double t = v.sim.TimeS();
    const bool with_map = t >= *next_map_s;
    if (with_map) *next_map_s = t + 1.0 / rate;
    foxglove::RobotFrame frame =
        foxglove::FrameFromNavigator(v.navigator, t, v.new_frame, with_map, v.sonar);
    frame.true_pose = v.sim.TruePose();
    b->Submit(std::move(frame));
  });
  return bridge;
}

// Blocks SIGINT and SIGTERM in every thread started after this call and waits for one of them
// (or the duration) on the calling thread.
class SignalWaiter {
 public:
  SignalWaiter() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~SignalWaiter() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  void Wait(double duration_s) {
    if (duration_s > 0) {
      timespec t{static_cast<time_t>(duration_s),
                 static_cast<long>((duration_s - static_cast<time_t>(duration_s)) * 1e9)};
      sigtimedwait(&set_, nullptr, &t);
    } else {
      int sig = 0;
      sigwait(&set_, &sig);
    }
  }

 private:
  sigset_t set_;
  sigset_t old_;
};

FLOORNAV_COMMAND(serve, "serve",
                 "Run the navigator and serve the operator's web page (map, camera, 3D view)") {
  auto args = std::make_shared<ServeArgs>();
  cmd.add_option("--world", args->world, "simulated world: a built-in name or a world YAML file")
      ->default_val("office");
  cmd.add_option("--robot", args->robot, "robot: 'sim' (the simulator)")->default_val("sim");
  cmd.add_option("--port", args->server.port, "TCP port (0: any free port)")->default_val(8080);
  cmd.add_option("--bind", args->server.bind_address,
                 "address to listen on; anything but the loopback requires --token")
      ->default_val("127.0.0.1");
  cmd.add_option("--token", args->server.token,
                 "secret every API request must carry (at least 8 characters)");
  cmd.add_option("--web-dir", args->server.web_dir,
                 "the built page's folder (default: the build's)");
  cmd.add_option("--map-dir", args->server.map_dir, "folder where 'save map' writes")
      ->default_val(".");
  cmd.add_option("--reference-map", args->reference_map,
                 "ROS map (YAML) the navigator relocalizes against (Relocalize button)");
  cmd.add_option("--camera-rate", args->session.camera_rate_hz, "camera frames per second")
      ->default_val(5.0);
  cmd.add_option("--time-scale", args->session.time_scale,
                 "simulated seconds per real second (1: real time)")
      ->default_val(1.0);
  cmd.add_option("--duration", args->duration_s, "stop after this many seconds (0: never)")
      ->default_val(0.0);
  cmd.add_option("--foxglove-port", args->foxglove_port,
                 "also serve the run to Foxglove (foxglove.websocket.v1) on this port (0: any "
                 "free port; same --bind and --token as the page)");
  cmd.add_option("--foxglove-jpeg-quality", args->foxglove.jpeg_quality,
                 "JPEG quality of the Foxglove camera channel (the floor mask is a 1-bit PNG)")
      ->default_val(80);
  return [args](const GlobalOptions& globals) -> Expected<void> {
    auto config = LoadFloornavConfig(globals);
    if (!config) return tl::unexpected(config.error());
    if (args->robot != "sim") {
      return MakeError(ErrorCode::kUsage, "--robot '{}': only 'sim' is supported by serve yet",
                       args->robot);
    }
    if (args->server.web_dir.empty()) args->server.web_dir = web::DefaultWebDir();
    if (auto ok = web::Validate(args->server); !ok) {
      return MakeError(ErrorCode::kUsage, "{}", ok.error().message);
    }
    if (auto ok = web::Validate(args->session); !ok) {
      return MakeError(ErrorCode::kUsage, "{}", ok.error().message);
    }
    auto world = sim::LoadWorld(args->world);
    if (!world) return tl::unexpected(world.error());
    std::optional<mapping::OccupancyGrid> reference;
    if (!args->reference_map.empty()) {
      auto map = mapping::LoadRosMap(args->reference_map);
      if (!map) return tl::unexpected(map.error());
      reference = std::move(*map);
    }
    nav::NavigatorOptions nav_options;
    nav_options.vision = config->vision;
    nav_options.mapping = config->mapping;
    SignalWaiter signals;  // before any thread starts
    // Declared before the session, so it outlives the session's thread that feeds it.
    std::unique_ptr<foxglove::FoxgloveBridge> bridge;
    auto session = web::LiveSession::CreateSimulated(std::move(*world), config->sim, nav_options,
                                                     args->session, std::move(reference));
    if (!session) return tl::unexpected(session.error());
    if (args->foxglove_port >= 0) {
      auto started = StartFoxglove(*args, config->sim, **session);
      if (!started) return tl::unexpected(started.error());
      bridge = std::move(*started);
    }
    (*session)->Start();
    auto server = web::WebServer::Start(**session, args->server);
    if (!server) return tl::unexpected(server.error());
    if (globals.json) {
      nlohmann::json out{{"url", (*server)->Url()}, {"port", (*server)->port()}};
      if (bridge) {
        out["foxglove_url"] = bridge->Url();
        out["foxglove_port"] = bridge->port();
      }
      std::printf("%s\n", JsonText(out).c_str());
    } else {
      std::printf("floornav serve: open %s (Ctrl-C to stop)\n", (*server)->Url().c_str());
      if (bridge) std::printf("floornav serve: Foxglove at %s\n", bridge->Url().c_str());
    }
    std::fflush(stdout);
    signals.Wait(args->duration_s);
    if (bridge) {
      const auto stats = bridge->Stats();
      bridge->Stop();
      spdlog::info("Foxglove: {} frames encoded, {} merged, {} messages sent, {} dropped",
                   stats.frames, stats.frames_replaced, stats.server.sent, stats.server.dropped);
    }
    (*server)->Stop();
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
