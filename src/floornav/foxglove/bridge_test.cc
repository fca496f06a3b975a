#include "floornav/foxglove/bridge.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include "floornav/foxglove/mcap_reader.h"
#include "floornav/nav/navigator.h"
#include "floornav/sim/camera_model.h"
#include "floornav/sim/simulator.h"
#include "floornav/sim/world.h"

namespace floornav::foxglove {
namespace {

namespace fs = std::filesystem;

// A short simulated run: the simulator, the navigator exploring, one RobotFrame per cycle.
class SimulatedRun {
 public:
  SimulatedRun() {
    auto world = sim::LoadWorld("office");
    FLOORNAV_CHECK(world.has_value());
    sim_ = std::make_unique<sim::Simulator>(std::move(*world), sim::SimulatorOptions{});
    nav_ = std::make_unique<nav::Navigator>(sim_->TrueCamera(), nav::NavigatorOptions{},
                                            sim_->SonarLayout());
    nav_->SetPose(sim_->TruePose());
    nav_->Explore();
  }
  CameraInfo Camera() const {
    const auto& options = sim_->options().camera;
    auto info = MakeCameraInfo(sim_->TrueCamera(), sim::CameraMatrix(options.intrinsics));
    FLOORNAV_CHECK(info.has_value());
    return *info;
  }
  const std::vector<robot::SonarTransducer>& Layout() const { return sim_->SonarLayout(); }
  // One 10 Hz cycle with a camera frame every other cycle (5 Hz).
  RobotFrame Cycle(int i) {
    sim_->Step(FromSeconds(0.1));
    nav::SensorInputs inputs;
    inputs.now = sim_->Now();
    inputs.odometry = *sim_->ReadOdometry();
    auto sonar = sim_->ReadSonar();
    if (sonar) inputs.sonar = *sonar;
    const bool new_frame = i % 2 == 0;
    if (new_frame) inputs.frame = *sim_->Capture();
    const auto command = nav_->Update(inputs);
    (void)sim_->SetVelocity(command.linear_mps, command.angular_radps);
    RobotFrame f = FrameFromNavigator(*nav_, sim_->TimeS(), new_frame, i % 5 == 0,
                                      sonar ? std::optional(*sonar) : std::nullopt);
    f.true_pose = sim_->TruePose();
    return f;
  }

 private:
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<nav::Navigator> nav_;
};

TEST(McapRecorder, RecordsEveryChannelOfARun) {
  fs::create_directories(FLOORNAV_MCAP_TEST_DIR);
  const std::string path = (fs::path(FLOORNAV_MCAP_TEST_DIR) / "recorder_office.mcap").string();
  SimulatedRun run;
  {
    auto recorder = McapRecorder::Open(path, {}, {}, run.Camera(), run.Layout());
    ASSERT_TRUE(recorder) << recorder.error().ToString();
    for (int i = 0; i < 40; ++i) ASSERT_TRUE((*recorder)->Record(run.Cycle(i)));
    ASSERT_TRUE((*recorder)->Finish());
  }
  auto reader = McapReader::Open(path);
  ASSERT_TRUE(reader) << reader.error().ToString();
  ASSERT_TRUE((*reader)->Verify()) << (*reader)->Verify().error().ToString();
  const auto& s = (*reader)->summary();
  ASSERT_EQ(s.channels.size(), Topics().size());
  std::map<std::string, std::uint64_t> per_topic;
  for (const auto& [id, count] : s.statistics->channel_message_counts) {
    per_topic[s.channels.at(id).topic] = count;
  }
  EXPECT_EQ(per_topic["/camera/image"], 20u);
  EXPECT_EQ(per_topic["/camera/floor_mask"], 20u);
  EXPECT_EQ(per_topic["/tf"], 40u * 4);
  EXPECT_EQ(per_topic["/map"], 8u);
  EXPECT_EQ(per_topic["/sonar"], 40u);
  EXPECT_GE(per_topic["/camera/calibration"], 4u);
  EXPECT_GE(per_topic["/status"], 4u);
  EXPECT_GE(per_topic["/trajectory"], 8u);
  EXPECT_GE(per_topic["/explore"], 1u);  // the run explores
}

// A raw WebSocket client: the handshake, one masked text frame, then nothing read.
int ConnectAndSubscribe(int port, const std::string& path, bool subscribe) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return -1;
  const std::string request = "GET " + path +
                              " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                              "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                              "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                              "Sec-WebSocket-Version: 13\r\n"
                              "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
  (void)::write(fd, request.data(), request.size());
  std::string response;
  char c;
  while (response.find("\r\n\r\n") == std::string::npos && ::read(fd, &c, 1) == 1) response += c;
  if (response.rfind("HTTP/1.1 101", 0) != 0) {
    ::close(fd);
    return -2;
  }
  if (subscribe) {
    const std::string text = R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":1}]})";
    std::string frame = {static_cast<char>(0x81), static_cast<char>(0x80 | text.size())};
    const char mask[4] = {1, 2, 3, 4};
    frame.append(mask, 4);
    for (std::size_t i = 0; i < text.size(); ++i) frame += static_cast<char>(text[i] ^ mask[i % 4]);
    (void)::write(fd, frame.data(), frame.size());
  }
  return fd;
}

std::unique_ptr<WsServer> StartServer(WsServerOptions options) {
  options.port = 0;
  std::string error;
  auto server =
      WsServer::Start(options, {{1, "/big", "json", "x", "{}", "jsonschema"}}, {}, &error);
  EXPECT_TRUE(server) << error;
  return server;
}

TEST(WsServer, ASlowClientDropsMessagesAndNeverBlocksThePublisher) {
  WsServerOptions options;
  options.max_client_backlog_bytes = 1u << 20;
  auto server = StartServer(options);
  const int fd = ConnectAndSubscribe(server->port(), "/", true);
  ASSERT_GE(fd, 0);
  for (int i = 0; i < 200 && !server->HasSubscribers(1); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(server->HasSubscribers(1));
  const std::string payload(256 * 1024, 'x');
  double worst_ms = 0;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    server->Publish(1, i, payload);
    worst_ms = std::max(
        worst_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const WsStats stats = server->Stats();
  EXPECT_EQ(stats.clients, 1);
  EXPECT_GT(stats.dropped, 100u);                    // the client reads nothing: most are dropped
  EXPECT_LT(stats.sent * payload.size(), 8u << 20);  // what was sent is bounded by the backlog
  EXPECT_LT(worst_ms, 50.0);
  server->Stop();
  ::close(fd);
}

TEST(WsServer, OtherAddressesNeedATokenInTheUrl) {
  WsServerOptions open;
  open.bind_address = "0.0.0.0";
  std::string error;
  EXPECT_FALSE(WsServer::Start(open, {}, {}, &error));
  EXPECT_NE(error.find("token"), std::string::npos);

  WsServerOptions options;
  options.token = "s3cret-token";
  auto server = StartServer(options);
  EXPECT_EQ(ConnectAndSubscribe(server->port(), "/", false), -2);
  EXPECT_EQ(ConnectAndSubscribe(server->port(), "/?token=wrong-token", false), -2);
  const int fd = ConnectAndSubscribe(server->port(), "/?token=s3cret-token", false);
  EXPECT_GE(fd, 0);
  EXPECT_NE(server->Url().find("?token=s3cret-token"), std::string::npos);
  server->Stop();
  if (fd >= 0) ::close(fd);
}

}  // namespace
}  // namespace floornav::foxglove
