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
#include "floornav/mapping/map_io.h"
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
};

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
    auto session = web::LiveSession::CreateSimulated(std::move(*world), config->sim, nav_options,
                                                     args->session, std::move(reference));
    if (!session) return tl::unexpected(session.error());
    (*session)->Start();
    auto server = web::WebServer::Start(**session, args->server);
    if (!server) return tl::unexpected(server.error());
    if (globals.json) {
      std::printf(
          "%s\n",
          JsonText(nlohmann::json{{"url", (*server)->Url()}, {"port", (*server)->port()}}).c_str());
    } else {
      std::printf("floornav serve: open %s (Ctrl-C to stop)\n", (*server)->Url().c_str());
    }
    std::fflush(stdout);
    signals.Wait(args->duration_s);
    (*server)->Stop();
    return {};
  };
}

}  // namespace
}  // namespace floornav::app
