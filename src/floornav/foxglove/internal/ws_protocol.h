// What the foxglove.websocket.v1 server reads from a client, without a socket: the WebSocket
// frames (websocketpp's RFC 6455 decoder, set up as the server's endpoint sets it up) and the
// client's JSON and binary messages (ws_server.cc calls these for every message). Not part of
// the module's interface.
//
// This header and ws_protocol.cc use only the standard library (ws_protocol.cc is built as
// C++17 with websocketpp, like ws_server.cc).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "floornav/foxglove/ws_server.h"

namespace floornav::foxglove::ws {

// One client's state: its subscriptions and the channels it advertised.
struct ClientState {
  std::map<std::uint32_t, std::uint32_t> subscription_of_channel;  // channel -> subscription
  std::map<std::uint32_t, WsClientMessage> advertised;             // client channel -> topic
};

enum StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };
struct Status {
  int level = kInfo;
  std::string message;  // UTF-8 (built from text the JSON parser accepted)
};

// What one client message asks of the server, in order.
struct Decoded {
  std::vector<Status> statuses;                            // to send back to the client
  std::vector<std::pair<std::uint32_t, int>> subscribers;  // channel, +1 or -1
  std::optional<WsClientMessage> message;                  // a publish on an advertised channel
};

// A text message: subscribe, unsubscribe, advertise, unadvertise (anything else is answered with
// a status). Only `channels` may be subscribed and only `client_topics` advertised. Never throws.
Decoded DecodeClientText(std::string_view text, const std::vector<WsChannel>& channels,
                         const std::vector<std::string>& client_topics, ClientState& client);
// A binary message: op 0x01, the client channel id (u32 little-endian), the payload.
Decoded DecodeClientBinary(std::string_view bytes, const ClientState& client);

// A message reassembled from the client's frames.
struct FrameMessage {
  enum Kind { kText, kBinary, kPing, kPong, kClose };
  Kind kind = kText;
  std::string payload;  // unmasked; text is valid UTF-8
  // kClose: the status code (0 when the payload holds none) and the reason.
  std::uint16_t close_code = 0;
  std::string close_reason;
};

// The decoder websocketpp runs on each server connection after the handshake: a server-side
// RFC 6455 (hybi13) processor, masked client frames, fragmentation, control frames, UTF-8
// checks, and messages of at most `max_message_bytes` (WsServerOptions::max_client_message_bytes,
// which the server hands to its endpoint). The first protocol error ends the stream, as it ends
// the connection.
class FrameDecoder {
 public:
  explicit FrameDecoder(std::size_t max_message_bytes);
  ~FrameDecoder();
  FrameDecoder(const FrameDecoder&) = delete;
  FrameDecoder& operator=(const FrameDecoder&) = delete;

  // Feeds bytes from the socket; complete messages are appended to `out`. False (with `error`
  // set) on a protocol error: the rest of the stream is then ignored.
  bool Consume(std::string_view bytes, std::vector<FrameMessage>& out, std::string* error);
  bool failed() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace floornav::foxglove::ws
