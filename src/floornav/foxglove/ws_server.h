// A foxglove.websocket.v1 server (github.com/foxglove/ws-protocol, docs/spec.md) on websocketpp
// and standalone asio: serverInfo, advertise, subscribe/unsubscribe, binary message data, and
// the `clientPublish` capability for a fixed set of client topics (floornav: /goal).
//
//   auto server = WsServer::Start(options, channels, on_client_message, &error);
//   server->Publish(channel_id, timestamp_ns, json_payload);   // any thread, never blocks
//   server->Stop();
//
// Publish never waits for a client: each client has a bounded backlog (bytes queued in the
// socket), and a message that would overflow it is dropped for that client and counted. One
// network thread does all socket work; callbacks for client messages run on it.
//
// Security: loopback by default; any other bind address requires a token, which a client must
// pass as `?token=...` in the URL. Without a token the Host header must name the loopback (no
// DNS rebinding).
//
// This header and ws_server.cc use only the standard library: websocketpp 0.8 does not compile
// as C++20, so ws_server.cc is built as C++17 (see CMakeLists.txt).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace floornav::foxglove {

struct WsChannel {
  std::uint32_t id = 0;  // unique, chosen by the caller
  std::string topic;
  std::string encoding = "json";
  std::string schema_name;
  std::string schema;  // JSON Schema text
  std::string schema_encoding = "jsonschema";
};

struct WsServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 8765;  // 0: any free port (see WsServer::port())
  std::string token;
  std::string name = "floornav";
  std::size_t max_client_backlog_bytes = 8u << 20;  // per client, queued in its socket
  std::size_t max_pending_publishes = 64;           // handed to the network thread, all clients
  std::size_t max_client_message_bytes = 1u << 20;
  std::vector<std::string> client_topics = {"/goal"};  // what clients may publish
};

struct WsClientMessage {
  std::string topic;
  std::string encoding;
  std::string schema_name;
  std::string payload;
};

struct WsStats {
  std::uint64_t sent = 0;     // message data frames handed to a socket
  std::uint64_t dropped = 0;  // not sent: a client's backlog was full, or the server busy
  std::uint64_t client_messages = 0;
  int clients = 0;
};

class WsServer {
 public:
  using ClientMessageHandler = std::function<void(const WsClientMessage&)>;
  // Binds and starts the network thread; nullptr with `*error` set when the options are
  // invalid or the address cannot be bound.
  static std::unique_ptr<WsServer> Start(WsServerOptions options, std::vector<WsChannel> channels,
                                         ClientMessageHandler on_client_message,
                                         std::string* error);
  ~WsServer();  // Stop()
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  int port() const;
  // "ws://HOST:PORT" with ?token=... when a token is set.
  std::string Url() const;
  // Whether any client subscribes to the channel now (to skip encoding for nobody).
  bool HasSubscribers(std::uint32_t channel_id) const;
  // Sends to every subscriber of the channel; thread-safe, never blocks.
  void Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string_view payload);
  WsStats Stats() const;
  // Closes every connection and joins the network thread. Idempotent.
  void Stop();

  struct Impl;

 private:
  explicit WsServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool IsLoopback(std::string_view address);

}  // namespace floornav::foxglove
