#include "floornav/app/web/server.h"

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

#include "floornav/app/web/api_handlers.h"
#include "floornav/core/checked.h"
#include "floornav/core/file_util.h"
#include "floornav/core/json_text.h"
#include "floornav/core/limits.h"
#include "floornav/core/log.h"

namespace floornav::app::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string ContentTypeFor(const fs::path& path) {
  static const std::map<std::string, std::string> kTypes = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".txt", "text/plain; charset=utf-8"},
      {".woff2", "font/woff2"},
  };
  const auto it = kTypes.find(path.extension().string());
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

Expected<std::map<std::string, StaticFile>> LoadStaticFiles(const std::string& dir,
                                                            std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return MakeError(ErrorCode::kNotFound,
                     "page folder '{}' not found (build the page: it is part of the build)", dir);
  }
  std::map<std::string, StaticFile> files;
  std::size_t total = 0;
  // The default options do not follow directory symlinks; file symlinks are skipped below.
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (it->is_symlink(ec) || !it->is_regular_file(ec)) continue;
    const std::string relative = fs::relative(it->path(), dir, ec).generic_string();
    if (ec || relative.empty() || relative.starts_with("..")) continue;
    auto body = ReadFile(it->path().string());
    if (!body) return tl::unexpected(body.error());
    total += body->size();
    if (total > max_bytes) {
      return MakeError(ErrorCode::kInvalidArgument, "page folder '{}' holds more than {} bytes",
                       dir, max_bytes);
    }
    files["/" + relative] = {ContentTypeFor(it->path()), std::move(*body)};
  }
  if (ec) return MakeError(ErrorCode::kIo, "cannot list page folder '{}': {}", dir, ec.message());
  if (!files.count("/index.html")) {
    return MakeError(ErrorCode::kNotFound, "page folder '{}' has no index.html", dir);
  }
  return files;
}

}  // namespace

bool IsLoopbackAddress(const std::string& address) {
  return address == "localhost" || address == "::1" || address.starts_with("127.");
}

Expected<void> Validate(const ServerOptions& o) {
  if (o.bind_address.empty()) return MakeError(ErrorCode::kInvalidArgument, "empty bind address");
  if (!IsLoopbackAddress(o.bind_address) && o.token.empty()) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "binding to '{}' (not the loopback) requires --token", o.bind_address);
  }
  if (!o.token.empty() && o.token.size() < 8) {
    return MakeError(ErrorCode::kInvalidArgument, "the token must be at least 8 characters");
  }
  if (o.port < 0 || o.port > 65535) {
    return MakeError(ErrorCode::kInvalidArgument, "port {} out of range 0..65535", o.port);
  }
  if (o.max_body_bytes == 0 || o.max_event_streams < 1 || !(o.event_rate_hz > 0.0) ||
      o.event_rate_hz > 100.0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "body limit, event streams and event rate (0, 100] Hz must be positive");
  }
  return {};
}

struct WebServer::Impl {
  ServerOptions options;
  ApiHandlers handlers;
  httplib::Server http;
  std::thread thread;
  int port = 0;
  std::once_flag stopped;

  Impl(Session& s, ServerOptions o, std::map<std::string, StaticFile> files)
      : options(std::move(o)), handlers(s, options, std::move(files)) {}

  void Routes();
};

void WebServer::Impl::Routes() {
  http.set_payload_max_length(options.max_body_bytes);
  http.set_keep_alive_timeout(2);
  http.set_read_timeout(5);
  http.set_write_timeout(5);
  const std::size_t threads = static_cast<std::size_t>(options.max_event_streams) + 8;
  http.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404) {
      SendJsonError(res, 404, "not_found", "no such resource: " + req.path);
    } else if (res.status == 413) {
      SendJsonError(res, 413, "payload_too_large", "request body too large");
    } else {
      SendJsonError(res, res.status, "bad_request",
                    fmt::format("the request failed with HTTP status {}", res.status));
    }
  });
  http.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr e) {
        std::string what = "unexpected exception";
        try {
          if (e) std::rethrow_exception(e);
        } catch (const std::exception& ex) {
          what = ex.what();
        } catch (...) {
        }
        SendJsonError(res, 500, "internal", what);
      });
  auto handle = [this](const httplib::Request& req, httplib::Response& res) {
    handlers.Handle(req, res);
  };
  http.Get(R"(/.*)", handle);
  http.Post(R"(/.*)", handle);
}

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WebServer::~WebServer() { Stop(); }

Expected<std::unique_ptr<WebServer>> WebServer::Start(Session& session, ServerOptions options) {
  if (auto ok = Validate(options); !ok) return tl::unexpected(ok.error());
  auto files = LoadStaticFiles(options.web_dir, options.max_static_bytes);
  if (!files) return tl::unexpected(files.error());
  auto impl = std::make_unique<Impl>(session, std::move(options), std::move(*files));
  impl->Routes();
  const ServerOptions& o = impl->options;
  if (o.port == 0) {
    impl->port = impl->http.bind_to_any_port(o.bind_address);
    if (impl->port <= 0) {
      return MakeError(ErrorCode::kIo, "cannot bind to {} on any port", o.bind_address);
    }
  } else {
    if (!impl->http.bind_to_port(o.bind_address, o.port)) {
      return MakeError(ErrorCode::kIo, "cannot bind to {}:{} (address in use or not local?)",
                       o.bind_address, o.port);
    }
    impl->port = o.port;
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->http.listen_after_bind(); });
  // Stop() only ends a server that is already listening: wait (bounded) until it is.
  for (int i = 0; i < 500 && !impl->http.is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

int WebServer::port() const { return impl_->port; }

std::string WebServer::Url() const {
  const std::string& host = impl_->options.bind_address;
  const std::string shown = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  std::string url = fmt::format("http://{}:{}/", shown, impl_->port);
  if (!impl_->options.token.empty()) url += "?token=" + impl_->options.token;
  return url;
}

void WebServer::Stop() {
  if (!impl_) return;
  std::call_once(impl_->stopped, [this] {
    impl_->handlers.Stop();
    impl_->http.stop();
    if (impl_->thread.joinable()) impl_->thread.join();
  });
}

}  // namespace floornav::app::web
