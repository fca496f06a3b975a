// The web server's request handlers, without a socket. The input is a request as text:
//
//   METHOD TARGET            (e.g. "POST /api/goal?token=x")
//   Name: value              (headers, until an empty line)
//   body...
//
// parsed into an httplib::Request the way cpp-httplib fills it (decoded path, query params),
// then handed to ApiHandlers. Every answer must be a valid status with valid JSON for JSON
// content types; an event stream's first chunks are produced too.
#include <nlohmann/json.hpp>

#include "floornav/app/web/api_handlers.h"
#include "floornav/core/check.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

using app::web::Session;

// A session that answers at once, writes nothing and reports text with invalid UTF-8.
class FuzzSession final : public Session {
 public:
  explicit FuzzSession(std::string status) : status_(std::move(status)) {
    map_ = mapping::OccupancyGrid(mapping::GridGeometry{8, 6, 0.5, {-1, -1}});
    map_.set(3, 3, mapping::CellState::kOccupied);
  }
  app::web::SessionSnapshot Snapshot() const override {
    app::web::SessionSnapshot s;
    s.sequence = 1;
    s.mode = "idle\xc3";
    s.status_text = status_;
    s.path = {{0, 0}, {1, 1}};
    s.trajectory = {{0, 0}};
    s.goal = Point2{1, 1};
    return s;
  }
  bool WaitForUpdate(std::uint64_t after, Duration) const override { return after < 1; }
  Expected<app::web::MapLayer> Map(app::web::Layer layer) const override {
    if (layer == app::web::Layer::kGrown) {
      return MakeError(ErrorCode::kUnsupported, "no planner map yet: {}", status_);
    }
    return app::web::MapLayer{1, map_};
  }
  cv::Mat CameraImage() const override { return {}; }
  cv::Mat FloorMask() const override { return {}; }
  Expected<app::web::GoalAnswer> SetGoal(Point2 goal) override {
    FLOORNAV_CHECK(IsFinite(goal));
    if (goal.x < 0) return MakeError(ErrorCode::kOutOfMap, "goal {} outside: {}", goal.x, status_);
    return app::web::GoalAnswer{{{0, 0}, goal}, 1.0};
  }
  Expected<void> Explore() override { return {}; }
  Expected<void> Stop() override { return {}; }
  Expected<void> Resume() override { return {}; }
  Expected<void> ReturnHome() override { return {}; }
  Expected<void> Relocalize() override {
    throw std::runtime_error("relocalize exploded: " + status_);  // the handler must catch it
  }
  Expected<void> SetPose(Pose2 pose) override {
    FLOORNAV_CHECK(IsFinite(pose));
    return {};
  }
  Expected<void> SaveMap(const std::string& yaml_path) override {
    // The name is confined to the map folder: no separators, no "..".
    FLOORNAV_CHECK(yaml_path.rfind("maps/", 0) == 0);
    FLOORNAV_CHECK(yaml_path.find('/', 5) == std::string::npos);
    FLOORNAV_CHECK(yaml_path.find("..") == std::string::npos);
    return {};
  }

 private:
  std::string status_;
  mapping::OccupancyGrid map_;
};

httplib::Request ParseRequest(std::string_view text) {
  httplib::Request req;
  auto next_line = [&text]() {
    const auto end = text.find('\n');
    std::string line(text.substr(0, end));
    text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  const std::string first = next_line();
  const auto space = first.find(' ');
  req.method = first.substr(0, space);
  req.target = space == std::string::npos ? "/" : first.substr(space + 1);
  const auto question = req.target.find('?');
  req.path = httplib::detail::decode_url(req.target.substr(0, question), false);
  if (question != std::string::npos) {
    httplib::detail::parse_query_text(req.target.substr(question + 1), req.params);
  }
  while (!text.empty()) {
    const std::string line = next_line();
    if (line.empty()) break;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    if (!value.empty() && value.front() == ' ') value.erase(0, 1);
    req.headers.emplace(line.substr(0, colon), value);
  }
  req.body = std::string(text);
  return req;
}

void CheckResponse(const httplib::Response& res) {
  // -1: not set by the handler, which cpp-httplib sends as 200.
  FLOORNAV_CHECK(res.status == -1 || (res.status >= 100 && res.status <= 599));
  if (res.get_header_value("Content-Type").starts_with("application/json")) {
    const auto body = nlohmann::json::parse(res.body, nullptr, false);
    FLOORNAV_CHECK(!body.is_discarded());
  }
}

}  // namespace

int FuzzWebRequest(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = AsText(data, size);
  httplib::Request req = ParseRequest(text);
  if (!req.has_header("Host")) req.headers.emplace("Host", "127.0.0.1:8080");
  // The session's texts carry the request's own bytes (often not UTF-8).
  FuzzSession session(req.path + "\xff\xfe");
  app::web::ServerOptions options;
  options.map_dir = "maps";
  if (size % 2 == 1) {
    options.bind_address = "0.0.0.0";
    options.token = "fuzz-token-123";
  }
  app::web::ApiHandlers handlers(session, options,
                                 {{"/index.html", {"text/html", "<html></html>"}}});
  httplib::Response res;
  handlers.Handle(req, res);
  CheckResponse(res);
  if (res.content_provider_) {
    // The event stream: its first two chunks (hello, then a state event).
    std::string streamed;
    httplib::DataSink sink;
    sink.write = [&streamed](const char* d, std::size_t n) {
      streamed.append(d, n);
      return true;
    };
    sink.is_writable = [] { return true; };
    for (std::size_t offset = 0; offset < 2; ++offset) {
      if (!res.content_provider_(offset, 0, sink)) break;
    }
    FLOORNAV_CHECK(streamed.find("event: state\ndata: ") != std::string::npos);
    const auto start = streamed.find("data: ") + 6;
    const auto event = nlohmann::json::parse(
        streamed.substr(start, streamed.find("\n\n", start) - start), nullptr, false);
    FLOORNAV_CHECK(!event.is_discarded());
  }
  return 0;
}

}  // namespace floornav::fuzz
