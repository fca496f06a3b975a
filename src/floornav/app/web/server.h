// The operator's web server: serves the page (static files preloaded from one folder) and the
// JSON + Server-Sent-Events API documented in docs/web.md, on top of a Session.
//
//   auto server = WebServer::Start(session, options);   // binds, serves in its own threads
//   std::cout << (*server)->Url();                      // "http://127.0.0.1:8080/"
//   ...
//   (*server)->Stop();                                  // or destroy it
//
// Security: loopback by default; any other bind address requires a token, which every /api/
// request must then carry (Authorization: Bearer T, or ?token=T for the event stream). Without a
// token the Host header must name the loopback (no DNS rebinding). POSTs must be JSON (so no
// other site's form can post here), bodies are bounded, and only files found in the page's
// folder at start are served (no path traversal, no symlinks followed).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "floornav/app/web/session.h"
#include "floornav/core/error.h"

namespace floornav::app::web {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 8080;            // 0: any free port (see WebServer::port())
  std::string token;          // required when bind_address is not a loopback address
  std::string web_dir;        // the built page (index.html, app.js, ...)
  std::string map_dir = ".";  // where "save map" writes NAME.yaml and NAME.pgm
  std::size_t max_body_bytes = 16 * 1024;
  double event_rate_hz = 10.0;               // live updates per second at most
  int max_event_streams = 8;                 // concurrent /api/events clients
  std::size_t max_static_bytes = 64u << 20;  // refuse page folders larger than this
};

Expected<void> Validate(const ServerOptions& options);
// True for 127.0.0.0/8, ::1 and "localhost".
bool IsLoopbackAddress(const std::string& address);

class WebServer {
 public:
  // Validates the options, loads the page's files, binds and starts serving. Errors:
  // kInvalidArgument (options), kNotFound (web_dir or its index.html), kIo (cannot bind).
  static Expected<std::unique_ptr<WebServer>> Start(Session& session, ServerOptions options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const;
  // The address to open, with ?token=... when a token is set.
  std::string Url() const;
  // Stops serving; returns once every request thread has finished. Idempotent.
  void Stop();

  struct Impl;

 private:
  explicit WebServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::app::web
