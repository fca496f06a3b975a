// The web API against the scripted FakeSession: every endpoint, good and bad requests. Servers
// bind 127.0.0.1 on a free port; every wait is bounded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "floornav/app/web/api_handlers.h"
#include "floornav/app/web/fake_session.h"
#include "floornav/app/web/json_views.h"
#include "floornav/app/web/server.h"
#include "floornav/core/testing/test_support.h"

namespace floornav::app::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

class WebServerTest : public ::testing::Test {
 protected:
  void SetUp() override { StartServer({}); }

  void StartServer(const std::string& token, int max_streams = 8) {
    server_.reset();
    WriteText(page_dir() / "index.html", "<html>floornav page</html>");
    WriteText(page_dir() / "js" / "app.js", "console.log('hi')");
    WriteText(temp_.path() / "secret.txt", "top secret");
    ServerOptions options;
    options.port = 0;
    options.web_dir = page_dir().string();
    options.map_dir = temp_.path().string();
    options.token = token;
    options.max_body_bytes = 1024;
    options.max_event_streams = max_streams;
    auto server = WebServer::Start(session_, options);
    ASSERT_TRUE(server) << server.error().ToString();
    server_ = std::move(*server);
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    client_->set_read_timeout(5);
    client_->set_connection_timeout(2);
  }

  fs::path page_dir() const { return temp_.path() / "page"; }

  httplib::Result Post(const std::string& path, const std::string& body,
                       const std::string& type = "application/json") {
    return client_->Post(path.c_str(), body, type.c_str());
  }

  static json Json(const httplib::Result& r) { return json::parse(r->body); }
  static std::string ErrorCodeOf(const httplib::Result& r) {
    return Json(r)["error"]["code"].get<std::string>();
  }

  floornav::testing::TempDir temp_;
  FakeSession session_;
  std::unique_ptr<WebServer> server_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(WebServerTest, ServesThePageAtTheRoot) {
  auto r = client_->Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "<html>floornav page</html>");
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
}

TEST_F(WebServerTest, ServesFilesInSubfoldersOfThePage) {
  auto r = client_->Get("/js/app.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
}

TEST_F(WebServerTest, RefusesPathsOutsideThePageFolder) {
  for (const char* path : {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt",
                           "/..%2fsecret.txt", "//secret.txt"}) {
    auto r = client_->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_GE(r->status, 400) << path;
    EXPECT_EQ(r->body.find("top secret"), std::string::npos) << path;
  }
}

TEST_F(WebServerTest, DoesNotFollowSymlinksOutOfThePageFolder) {
  fs::create_symlink(temp_.path() / "secret.txt", page_dir() / "link.txt");
  StartServer({});
  auto r = client_->Get("/link.txt");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
}

TEST_F(WebServerTest, RefusesToStartWithoutThePage) {
  ServerOptions options;
  options.port = 0;
  options.web_dir = (temp_.path() / "missing").string();
  auto server = WebServer::Start(session_, options);
  ASSERT_FALSE(server);
  EXPECT_EQ(server.error().code, ErrorCode::kNotFound);
}

TEST_F(WebServerTest, StateReportsTheSnapshot) {
  auto r = client_->Get("/api/state");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const json state = Json(r);
  EXPECT_EQ(state["mode"], "idle");
  EXPECT_DOUBLE_EQ(state["pose"]["x"].get<double>(), 1.0);
  EXPECT_TRUE(state["goal"].is_null());
  EXPECT_EQ(state["sonar"]["readings"].size(), 8u);
  EXPECT_GT(state["map_version"].get<int>(), 0);
}

TEST_F(WebServerTest, StateCarriesTheExplorationsFrontiersAndView) {
  EXPECT_TRUE(Json(client_->Get("/api/state"))["exploration"].is_null());
  ASSERT_EQ(Post("/api/explore", "")->status, 200);
  const json e = Json(client_->Get("/api/state"))["exploration"];
  ASSERT_TRUE(e.is_object()) << e.dump();
  ASSERT_EQ(e["frontiers"].size(), 2u);
  EXPECT_EQ(e["frontiers"][0]["fate"], "open");
  EXPECT_EQ(e["frontiers"][1]["fate"], "dropped");
  EXPECT_EQ(e["frontiers"][0]["cells"].size(), 9u);
  EXPECT_DOUBLE_EQ(e["frontiers"][0]["centroid"][0].get<double>(), 3.0);  // 2 m ahead of (1, 1)
  EXPECT_EQ(e["view"]["frontier"], 0);
  EXPECT_DOUBLE_EQ(e["view"]["pose"]["x"].get<double>(), 1.0);
  EXPECT_EQ(e["view"]["outline"].size(), 4u);
  // A goal ends the exploration and its picture.
  ASSERT_EQ(Post("/api/goal", R"({"x": 2.0, "y": 1.0})")->status, 200);
  EXPECT_TRUE(Json(client_->Get("/api/state"))["exploration"].is_null());
}

TEST_F(WebServerTest, InfoSaysWhetherATokenIsNeeded) {
  auto r = client_->Get("/api/info");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(Json(r)["token_required"], false);
}

TEST_F(WebServerTest, MapHoldsEveryCellOfTheGrid) {
  auto r = client_->Get("/api/map");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const json map = Json(r);
  const int cells = map["width"].get<int>() * map["height"].get<int>();
  const std::string& b64 = map["cells"].get_ref<const std::string&>();
  EXPECT_EQ(b64.size(), static_cast<std::size_t>((cells + 2) / 3 * 4));
  EXPECT_DOUBLE_EQ(map["resolution_m"].get<double>(), 0.05);
}

TEST_F(WebServerTest, GrownLayerIsServedAndBadLayersAreRefused) {
  auto grown = client_->Get("/api/map?layer=grown");
  ASSERT_TRUE(grown);
  EXPECT_EQ(grown->status, 200);
  EXPECT_EQ(Json(grown)["layer"], "grown");
  auto bad = client_->Get("/api/map?layer=lava");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(Json(bad)["error"]["message"].get<std::string>().find("lava"), std::string::npos);
}

TEST_F(WebServerTest, CameraAndMaskAreImages) {
  auto jpg = client_->Get("/api/camera.jpg");
  ASSERT_TRUE(jpg);
  EXPECT_EQ(jpg->status, 200);
  EXPECT_EQ(jpg->get_header_value("Content-Type"), "image/jpeg");
  EXPECT_EQ(static_cast<unsigned char>(jpg->body[0]), 0xFF);
  auto png = client_->Get("/api/mask.png");
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200);
  EXPECT_EQ(png->body.substr(1, 3), "PNG");
}

TEST_F(WebServerTest, GoalInFreeSpaceReturnsThePathAndTheRobotDrives) {
  auto r = Post("/api/goal", R"({"x": 3.0, "y": 1.0})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json answer = Json(r);
  EXPECT_GE(answer["path"].size(), 2u);
  EXPECT_NEAR(answer["length_m"].get<double>(), 2.0, 1e-6);
  for (int i = 0; i < 10; ++i) session_.Tick(0.1);
  const json state = Json(client_->Get("/api/state"));
  EXPECT_EQ(state["mode"], "goto");
  EXPECT_GT(state["pose"]["x"].get<double>(), 1.2);
  EXPECT_EQ(state["goal"], json::array({3.0, 1.0}));
}

TEST_F(WebServerTest, GoalInsideAWallGetsThePlannersAnswer) {
  auto r = Post("/api/goal", R"({"x": 5.1, "y": 1.0})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  EXPECT_EQ(ErrorCodeOf(r), "goal_blocked");
  EXPECT_NE(Json(r)["error"]["message"].get<std::string>().find("obstacle"), std::string::npos);
}

TEST_F(WebServerTest, GoalOutsideTheMapIsRefused) {
  auto r = Post("/api/goal", R"({"x": 500, "y": 1.0})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  EXPECT_EQ(ErrorCodeOf(r), "out_of_map");
}

TEST_F(WebServerTest, MalformedGoalsAreBadRequests) {
  for (const char* body : {R"({"x": 1})", R"({"x": "one", "y": 2})", R"([1, 2])", "{x: 1",
                           R"({"x": 1e999, "y": 0})"}) {
    auto r = Post("/api/goal", body);
    ASSERT_TRUE(r) << body;
    EXPECT_EQ(r->status, 400) << body;
    EXPECT_FALSE(Json(r)["error"]["message"].get<std::string>().empty()) << body;
  }
  EXPECT_TRUE(session_.Calls().empty());
}

TEST_F(WebServerTest, PostsThatAreNotJsonAreRefused) {
  auto r = Post("/api/goal", "x=1&y=2", "application/x-www-form-urlencoded");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 415);
  auto plain = Post("/api/stop", "", "text/plain");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 415);
  EXPECT_TRUE(session_.Calls().empty());
}

TEST_F(WebServerTest, OversizedBodiesAreRefused) {
  const std::string big = R"({"x": 1, "y": 2, "pad": ")" + std::string(4096, 'a') + "\"}";
  auto r = Post("/api/goal", big);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
}

TEST_F(WebServerTest, GetOnACommandSaysUsePost) {
  auto r = client_->Get("/api/goal");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "POST");
}

TEST_F(WebServerTest, UnknownEndpointsAreJson404s) {
  auto get = client_->Get("/api/nothing");
  ASSERT_TRUE(get);
  EXPECT_EQ(get->status, 404);
  EXPECT_EQ(ErrorCodeOf(get), "not_found");
  auto post = Post("/api/nothing", "{}");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 404);
  EXPECT_EQ(ErrorCodeOf(post), "not_found");
}

TEST_F(WebServerTest, PoseSetsTheEstimate) {
  auto r = Post("/api/pose", R"({"x": 2.0, "y": 3.0, "yaw_rad": 7.0})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json state = Json(client_->Get("/api/state"));
  EXPECT_DOUBLE_EQ(state["pose"]["x"].get<double>(), 2.0);
  EXPECT_NEAR(state["pose"]["yaw_rad"].get<double>(), 7.0 - 2 * kPi, 1e-3);
}

TEST_F(WebServerTest, PoseWithoutHeadingIsABadRequest) {
  auto r = Post("/api/pose", R"({"x": 2.0, "y": 3.0})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(Json(r)["error"]["message"].get<std::string>().find("yaw_rad"), std::string::npos);
}

TEST_F(WebServerTest, CommandsReachTheSession) {
  for (const char* path :
       {"/api/stop", "/api/resume", "/api/explore", "/api/home", "/api/relocalize"}) {
    auto r = Post(path, "");
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
  }
  const auto calls = session_.Calls();
  for (const char* name : {"stop", "resume", "explore", "home", "relocalize"}) {
    EXPECT_NE(std::find(calls.begin(), calls.end(), name), calls.end()) << name;
  }
}

TEST_F(WebServerTest, CommandTheSessionRefusesGetsItsMessage) {
  auto r = Post("/api/resume", "{}");  // not paused
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  EXPECT_NE(Json(r)["error"]["message"].get<std::string>().find("not paused"), std::string::npos);
}

TEST_F(WebServerTest, SaveMapWritesARosMapInTheMapFolder) {
  auto r = Post("/api/map/save", R"({"name": "office_1"})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_TRUE(fs::exists(temp_.path() / "office_1.yaml"));
  EXPECT_TRUE(fs::exists(temp_.path() / "office_1.pgm"));
}

TEST_F(WebServerTest, SaveMapRefusesNamesWithFolders) {
  for (const char* body :
       {R"({"name": "../evil"})", R"({"name": "a/b"})", R"({"name": ""})", R"({"name": 3})"}) {
    auto r = Post("/api/map/save", body);
    ASSERT_TRUE(r) << body;
    EXPECT_EQ(r->status, 400) << body;
  }
  EXPECT_FALSE(fs::exists(temp_.path().parent_path() / "evil.yaml"));
}

// Reads the event stream until the first state event or the deadline.
std::string FirstEvent(int port, const std::string& path) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(5);
  std::string received;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  client.Get(path.c_str(), [&](const char* data, size_t n) {
    received.append(data, n);
    return received.find("\n\ndata") == std::string::npos &&
           received.find("event: state") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline;
  });
  return received;
}

TEST_F(WebServerTest, EventsStreamStateSnapshots) {
  session_.StartRealTime(20.0);
  const std::string received = FirstEvent(server_->port(), "/api/events");
  EXPECT_NE(received.find("event: state"), std::string::npos) << received;
}

TEST_F(WebServerTest, EventStreamsAreBounded) {
  StartServer({}, /*max_streams=*/1);
  session_.StartRealTime(20.0);
  std::atomic<bool> first_open{false};
  std::atomic<bool> done{false};
  std::thread holder([&] {
    httplib::Client client("127.0.0.1", server_->port());
    client.set_read_timeout(5);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    client.Get("/api/events", [&](const char*, size_t) {
      first_open = true;
      return !done && std::chrono::steady_clock::now() < deadline;
    });
  });
  for (int i = 0; i < 500 && !first_open; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(first_open);
  auto second = client_->Get("/api/events");
  done = true;
  holder.join();
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 503);
}

TEST_F(WebServerTest, ForeignHostHeadersAreRefusedWithoutAToken) {
  httplib::Headers headers = {{"Host", "evil.example:8080"}};
  auto r = client_->Get("/api/state", headers);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
}

TEST_F(WebServerTest, TokenGuardsTheApiButNotThePage) {
  StartServer("sesame-1234");
  auto page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  auto none = client_->Get("/api/state");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  auto wrong = client_->Get("/api/state", {{"Authorization", "Bearer sesame-9999"}});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  auto bearer = client_->Get("/api/state", {{"Authorization", "Bearer sesame-1234"}});
  ASSERT_TRUE(bearer);
  EXPECT_EQ(bearer->status, 200);
  auto query = client_->Get("/api/state?token=sesame-1234");
  ASSERT_TRUE(query);
  EXPECT_EQ(query->status, 200);
  auto post = Post("/api/stop", "{}");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 401);
  EXPECT_TRUE(session_.Calls().empty());
  EXPECT_EQ(server_->Url(),
            "http://127.0.0.1:" + std::to_string(server_->port()) + "/?token=sesame-1234");
}

TEST(WebServerOptionsTest, BindingBeyondTheLoopbackRequiresAToken) {
  ServerOptions options;
  options.bind_address = "0.0.0.0";
  auto ok = Validate(options);
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("--token"), std::string::npos);
  options.token = "long-enough-token";
  EXPECT_TRUE(Validate(options));
  EXPECT_TRUE(IsLoopbackAddress("127.0.0.1"));
  EXPECT_TRUE(IsLoopbackAddress("::1"));
  EXPECT_FALSE(IsLoopbackAddress("192.168.1.10"));
}

TEST(WebServerOptionsTest, BadPortsAndRatesAreRefused) {
  ServerOptions options;
  options.port = 70000;
  EXPECT_FALSE(Validate(options));
  options.port = 0;
  options.event_rate_hz = 0;
  EXPECT_FALSE(Validate(options));
}

TEST(ApiHandlersTest, EventsAndAnswersReplaceInvalidUtf8InsteadOfThrowing) {
  SessionSnapshot snapshot;
  snapshot.status_text = "goal \xff\xfe reached";
  snapshot.mode = "idle\xc3";
  const std::string chunk = StateEventChunk(snapshot);
  ASSERT_TRUE(chunk.starts_with("event: state\ndata: "));
  const auto json = nlohmann::json::parse(chunk.substr(19), nullptr, false);
  ASSERT_FALSE(json.is_discarded());
  EXPECT_EQ(json["status"], "goal \xef\xbf\xbd\xef\xbf\xbd reached");
}

TEST(ApiHandlersTest, DeepBodiesAndUnknownMethodsAreClientErrors) {
  EXPECT_EQ(JsonNestingDepth(R"({"a": [1, {"b": "[[[["}]})"), 3u);
  FakeSession session;
  ServerOptions options;
  ApiHandlers handlers(session, options, {});
  httplib::Request req;
  req.method = "POST";
  req.path = "/api/goal";
  req.headers.emplace("Host", "127.0.0.1");
  req.headers.emplace("Content-Type", "application/json");
  req.body = std::string(40, '[') + std::string(40, ']');
  httplib::Response res;
  handlers.Handle(req, res);
  EXPECT_EQ(res.status, 400);
  EXPECT_THAT(res.body, ::testing::HasSubstr("limit of 32"));
  req.body = R"({"x": 1e300, "y": 0})";
  res = httplib::Response();
  handlers.Handle(req, res);
  EXPECT_EQ(res.status, 400);
  EXPECT_THAT(res.body, ::testing::HasSubstr("outside the limit"));
  req.method = "DELETE";
  res = httplib::Response();
  handlers.Handle(req, res);
  EXPECT_EQ(res.status, 405);
}

}  // namespace
}  // namespace floornav::app::web
