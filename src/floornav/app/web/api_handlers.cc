// The web server's request handling (api_handlers.h): the pre-routing checks, the routes of
// docs/web.md and the event stream; the JSON views are in json_views.cc.
#include "floornav/app/web/api_handlers.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <thread>

#include "floornav/app/web/json_views.h"
#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/core/limits.h"
#include "floornav/core/log.h"

namespace floornav::app::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string CodeName(ErrorCode code) {
  if (code == ErrorCode::kIo) return "io";
  std::string s(ToString(code));
  std::replace_if(
      s.begin(), s.end(), [](char c) { return c == ' ' || c == '-'; }, '_');
  return s;
}

int HttpStatusFor(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kParse:
    case ErrorCode::kConfig:
    case ErrorCode::kUsage:
      return 400;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kGoalBlocked:
    case ErrorCode::kStartBlocked:
    case ErrorCode::kNoPath:
    case ErrorCode::kOutOfMap:
      return 422;
    case ErrorCode::kUnsupported:
    case ErrorCode::kNotLocalized:
    case ErrorCode::kNotConverged:
    case ErrorCode::kIllPosed:
      return 409;
    case ErrorCode::kTimeout:
      return 504;
    default:
      return 500;
  }
}

void SendJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(JsonText(body), "application/json");
}

void SendError(httplib::Response& res, const Error& error) {
  SendJsonError(res, HttpStatusFor(error.code), CodeName(error.code), error.message);
}

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]);
  }
  return diff == 0;
}

// The host part of a Host header: "127.0.0.1:8080" -> "127.0.0.1", "[::1]:80" -> "::1".
std::string HostName(const std::string& host_header) {
  if (host_header.starts_with("[")) {
    const auto end = host_header.find(']');
    return end == std::string::npos ? host_header : host_header.substr(1, end - 1);
  }
  return host_header.substr(0, host_header.find(':'));
}

// Reads a finite number field; an error message otherwise.
Expected<double> NumberField(const json& body, const char* name) {
  const auto it = body.find(name);
  if (it == body.end()) return MakeError(ErrorCode::kInvalidArgument, "missing field '{}'", name);
  if (!it->is_number()) {
    return MakeError(ErrorCode::kInvalidArgument, "field '{}' must be a number, got {}", name,
                     JsonText(*it));
  }
  const double v = it->get<double>();
  if (!std::isfinite(v)) {
    return MakeError(ErrorCode::kInvalidArgument, "field '{}' must be finite", name);
  }
  return v;
}

}  // namespace

void SendJsonError(httplib::Response& res, int status, std::string_view code,
                   std::string_view message) {
  SendJson(res, status, {{"error", {{"code", code}, {"message", message}}}});
}

std::string StateEventChunk(const SessionSnapshot& snapshot) {
  return "event: state\ndata: " + JsonText(SnapshotJson(snapshot)) + "\n\n";
}

ApiHandlers::ApiHandlers(Session& session, const ServerOptions& options,
                         std::map<std::string, StaticFile> files)
    : session_(session), options_(options), files_(std::move(files)) {}

void ApiHandlers::Handle(const httplib::Request& req, httplib::Response& res) {
  try {
    if (PreRoute(req, res)) return;
    Route(req, res);
  } catch (const std::exception& e) {
    res.headers.clear();
    SendJsonError(res, 500, "internal", e.what());
  } catch (...) {
    res.headers.clear();
    SendJsonError(res, 500, "internal", "unexpected exception");
  }
}

bool ApiHandlers::Authorized(const httplib::Request& req) const {
  if (options_.token.empty()) return true;
  std::string given;
  const std::string auth = req.get_header_value("Authorization");
  if (auth.starts_with("Bearer ")) {
    given = auth.substr(7);
  } else if (req.has_param("token")) {
    given = req.get_param_value("token");
  }
  return !given.empty() && ConstantTimeEquals(given, options_.token);
}

// True when the request was answered here (refused).
bool ApiHandlers::PreRoute(const httplib::Request& req, httplib::Response& res) const {
  if (options_.token.empty()) {
    // Loopback only: refuse pages of other origins reached through DNS rebinding.
    const std::string host = HostName(req.get_header_value("Host"));
    if (!IsLoopbackAddress(host)) {
      SendJsonError(res, 403, "forbidden", "Host must be a loopback address (start with --token)");
      return true;
    }
  }
  if (req.path.starts_with("/api/") && !Authorized(req)) {
    SendJsonError(res, 401, "unauthorized",
                  "missing or wrong token (Authorization: Bearer T, or ?token=T)");
    return true;
  }
  return false;
}

namespace {

// Parses a POST body as a JSON object ({} when empty); sends the 4xx itself on failure.
std::optional<json> Body(const httplib::Request& req, httplib::Response& res,
                         std::size_t max_bytes) {
  const std::string type = req.get_header_value("Content-Type");
  if (!type.starts_with("application/json")) {
    SendJsonError(res, 415, "unsupported_media_type",
                  "POST bodies must be JSON: send Content-Type: application/json");
    return std::nullopt;
  }
  if (req.body.empty()) return json::object();
  if (req.body.size() > max_bytes) {
    SendJsonError(res, 413, "payload_too_large",
                  fmt::format("request body of {} bytes exceeds the limit of {} bytes",
                              req.body.size(), max_bytes));
    return std::nullopt;
  }
  if (const std::size_t depth = JsonNestingDepth(req.body); depth > limits::kMaxJsonDepth) {
    SendJsonError(res, 400, "bad_request",
                  fmt::format("the body nests {} levels deep, more than the limit of {}", depth,
                              limits::kMaxJsonDepth));
    return std::nullopt;
  }
  json body = json::parse(req.body, nullptr, /*allow_exceptions=*/false);
  if (body.is_discarded() || !body.is_object()) {
    SendJsonError(res, 400, "bad_request", "the body must be a JSON object");
    return std::nullopt;
  }
  return body;
}

Expected<Point2> PointFields(const json& body) {
  auto x = NumberField(body, "x");
  if (!x) return tl::unexpected(x.error());
  auto y = NumberField(body, "y");
  if (!y) return tl::unexpected(y.error());
  for (const auto& [name, v] : {std::pair<const char*, double>{"x", *x}, {"y", *y}}) {
    if (auto ok = CheckedMagnitude(v, fmt::format("field '{}'", name), limits::kMaxCoordinateM);
        !ok) {
      return tl::unexpected(ok.error());
    }
  }
  return Point2{*x, *y};
}

}  // namespace

void ApiHandlers::Route(const httplib::Request& req, httplib::Response& res) {
  if (req.method == "GET" || req.method == "HEAD") return Get(req, res);
  if (req.method == "POST") return Post(req, res);
  res.set_header("Allow", "GET, POST");
  SendJsonError(res, 405, "method_not_allowed", "use GET, or POST with a JSON body");
}

void ApiHandlers::Get(const httplib::Request& req, httplib::Response& res) {
  const std::string& path = req.path;
  if (path == "/api/info") {
    return SendJson(res, 200,
                    {{"name", "floornav"},
                     {"version", "0.1.0"},
                     {"event_rate_hz", options_.event_rate_hz},
                     {"token_required", !options_.token.empty()}});
  }
  if (path == "/api/state") return SendJson(res, 200, SnapshotJson(session_.Snapshot()));
  if (path == "/api/map") {
    const std::string name = req.has_param("layer") ? req.get_param_value("layer") : "map";
    if (name != "map" && name != "grown") {
      return SendJsonError(res, 400, "bad_request",
                           "layer must be 'map' or 'grown', got '" + name + "'");
    }
    auto layer = session_.Map(name == "grown" ? Layer::kGrown : Layer::kMap);
    if (!layer) return SendError(res, layer.error());
    return SendJson(res, 200, MapJson(*layer, name));
  }
  if (path == "/api/camera.jpg" || path == "/api/mask.png") {
    const bool mask = path == "/api/mask.png";
    const cv::Mat img = mask ? session_.FloorMask() : session_.CameraImage();
    if (img.empty()) return SendJsonError(res, 404, "not_found", "no camera frame yet");
    std::vector<unsigned char> bytes;
    const bool ok = mask ? cv::imencode(".png", img, bytes)
                         : cv::imencode(".jpg", img, bytes, {cv::IMWRITE_JPEG_QUALITY, 80});
    if (!ok) return SendJsonError(res, 500, "internal", "cannot encode the image");
    res.set_header("Cache-Control", "no-store");
    res.set_content(std::string(bytes.begin(), bytes.end()), mask ? "image/png" : "image/jpeg");
    return;
  }
  if (path == "/api/events") return ServeEvents(res);
  // A GET of a POST-only endpoint: say so instead of a bare 404.
  for (const char* post : {"/api/goal", "/api/pose", "/api/stop", "/api/resume", "/api/explore",
                           "/api/home", "/api/relocalize", "/api/map/save"}) {
    if (path == post) {
      res.set_header("Allow", "POST");
      return SendJsonError(res, 405, "method_not_allowed", "use POST with a JSON body");
    }
  }
  if (path.starts_with("/api/")) {
    return SendJsonError(res, 404, "not_found", "no such API endpoint: " + path);
  }
  const auto it = files_.find(path == "/" ? "/index.html" : path);
  if (it == files_.end()) return SendJsonError(res, 404, "not_found", "no such file: " + path);
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_content(it->second.body, it->second.content_type);
}

void ApiHandlers::Post(const httplib::Request& req, httplib::Response& res) {
  const std::string& path = req.path;
  const std::map<std::string, std::function<Expected<void>()>> commands = {
      {"/api/stop", [this] { return session_.Stop(); }},
      {"/api/resume", [this] { return session_.Resume(); }},
      {"/api/explore", [this] { return session_.Explore(); }},
      {"/api/home", [this] { return session_.ReturnHome(); }},
      {"/api/relocalize", [this] { return session_.Relocalize(); }},
  };
  const auto command = commands.find(path);
  const bool known = command != commands.end() || path == "/api/goal" || path == "/api/pose" ||
                     path == "/api/map/save";
  if (!known) return SendJsonError(res, 404, "not_found", "no such resource: " + path);
  auto body = Body(req, res, options_.max_body_bytes);
  if (!body) return;
  if (command != commands.end()) {
    if (auto ok = command->second(); !ok) return SendError(res, ok.error());
    return SendJson(res, 200, {{"ok", true}});
  }
  if (path == "/api/goal") {
    auto goal = PointFields(*body);
    if (!goal) return SendError(res, goal.error());
    auto answer = session_.SetGoal(*goal);
    if (!answer) return SendError(res, answer.error());
    return SendJson(res, 200,
                    {{"ok", true},
                     {"goal", PointJson(*goal)},
                     {"path", PointsJson(answer->path, 10000)},
                     {"length_m", Round3(answer->length_m)}});
  }
  if (path == "/api/pose") {
    auto at = PointFields(*body);
    if (!at) return SendError(res, at.error());
    auto yaw = NumberField(*body, "yaw_rad");
    if (!yaw) return SendError(res, yaw.error());
    const Pose2 pose{at->x, at->y, NormalizeAngle(*yaw)};
    if (auto ok = session_.SetPose(pose); !ok) return SendError(res, ok.error());
    return SendJson(res, 200, {{"ok", true}, {"pose", PoseJson(pose)}});
  }
  // /api/map/save
  std::string name = "map";
  if (body->contains("name")) {
    if (!(*body)["name"].is_string()) {
      return SendJsonError(res, 400, "bad_request", "field 'name' must be a string");
    }
    name = (*body)["name"].get<std::string>();
  }
  static const std::regex kName("[A-Za-z0-9][A-Za-z0-9_-]{0,63}");
  if (name.size() > 64 || !std::regex_match(name, kName)) {
    return SendJsonError(res, 400, "bad_request",
                         "map name must be 1-64 letters, digits, '_' or '-' (no folders)");
  }
  const std::string yaml = (fs::path(options_.map_dir) / (name + ".yaml")).string();
  if (auto ok = session_.SaveMap(yaml); !ok) return SendError(res, ok.error());
  SendJson(res, 200, {{"ok", true}, {"yaml", yaml}});
}

void ApiHandlers::ServeEvents(httplib::Response& res) {
  if (open_streams_->fetch_add(1) >= options_.max_event_streams) {
    open_streams_->fetch_sub(1);
    return SendJsonError(res, 503, "too_many_streams", "too many open event streams");
  }
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
  const auto period = std::chrono::duration_cast<Duration>(
      std::chrono::duration<double>(1.0 / options_.event_rate_hz));
  auto last_sent = std::make_shared<std::uint64_t>(0);
  auto next = std::make_shared<std::chrono::steady_clock::time_point>();
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, period, last_sent, next](std::size_t, httplib::DataSink& sink) {
        if (stopping_) return false;
        try {
          if (*last_sent == 0) {
            const std::string hello = "retry: 1000\n\n";
            if (!sink.write(hello.data(), hello.size())) return false;
          }
          std::this_thread::sleep_until(*next);
          // Wait in short slices so Stop() and closed connections end the stream quickly.
          bool fresh = false;
          for (int i = 0; i < 10 && !fresh; ++i) {
            if (stopping_ || !sink.is_writable()) return false;
            fresh = session_.WaitForUpdate(*last_sent, std::chrono::milliseconds(100));
          }
          std::string chunk;
          if (fresh) {
            const SessionSnapshot snapshot = session_.Snapshot();
            *last_sent = snapshot.sequence;
            chunk = StateEventChunk(snapshot);
          } else {
            chunk = ": idle\n\n";  // keeps proxies and dead-connection detection honest
          }
          *next = std::chrono::steady_clock::now() + period;
          return sink.write(chunk.data(), chunk.size());
        } catch (const std::exception& e) {
          spdlog::error("event stream ended: {}", e.what());
          return false;
        }
      },
      [streams = open_streams_](bool) { streams->fetch_sub(1); });
}

}  // namespace floornav::app::web
