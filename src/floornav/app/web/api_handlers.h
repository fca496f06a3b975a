// The web server's request handling without a socket: the pre-routing checks (Host, token),
// the routes of docs/web.md and the event stream's chunks. WebServer feeds it the requests
// cpp-httplib parsed; tests and the fuzzer build httplib::Request values directly.
//
// Handle() never throws: an exception inside a route becomes a 500 JSON error, a body that is
// not JSON, too deep (limits::kMaxJsonDepth) or not an object a 400, and every JSON text is
// written with invalid UTF-8 replaced (JsonText), never thrown.
#pragma once

#include <httplib.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>

#include "floornav/app/web/server.h"
#include "floornav/app/web/session.h"

namespace floornav::app::web {

struct StaticFile {
  std::string content_type;
  std::string body;
};

class ApiHandlers {
 public:
  // `session` and `options` must outlive the handlers.
  ApiHandlers(Session& session, const ServerOptions& options,
              std::map<std::string, StaticFile> files);

  void Handle(const httplib::Request& req, httplib::Response& res);
  // Ends the event streams at their next chunk.
  void Stop() { stopping_ = true; }

 private:
  bool PreRoute(const httplib::Request& req, httplib::Response& res) const;
  bool Authorized(const httplib::Request& req) const;
  void Route(const httplib::Request& req, httplib::Response& res);
  void Get(const httplib::Request& req, httplib::Response& res);
  void Post(const httplib::Request& req, httplib::Response& res);
  void ServeEvents(httplib::Response& res);

  Session& session_;
  const ServerOptions& options_;
  std::map<std::string, StaticFile> files_;
  std::atomic<bool> stopping_{false};
  std::shared_ptr<std::atomic<int>> open_streams_ = std::make_shared<std::atomic<int>>(0);
};

// The event stream's "event: state" chunk for one snapshot.
std::string StateEventChunk(const SessionSnapshot& snapshot);
// A JSON error response {"error": {"code", "message"}} with `status`.
void SendJsonError(httplib::Response& res, int status, std::string_view code,
                   std::string_view message);

}  // namespace floornav::app::web
