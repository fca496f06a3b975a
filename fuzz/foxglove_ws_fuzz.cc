// What the Foxglove WebSocket server reads from a client (foxglove/internal/ws_protocol.h),
// without a socket. The first byte chooses what the rest is:
//
//   0: the bytes a client sends after the handshake, as frames in two socket reads (split
//      after the first byte / 4 bytes), each message handed to the server's decoding
//   1: one text message (subscribe, unsubscribe, advertise, unadvertise, ...)
//   2: one binary message, after the client advertised /goal as channel 1
//   3: one /goal payload (DecodeGoal)
//
// Every decoded message must keep the server's promises: subscriptions only to its channels,
// subscriber counts that never go negative, publishes only on client topics, statuses the
// server can send as JSON, and goals that are finite.
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "floornav/core/check.h"
#include "floornav/foxglove/encoders.h"
#include "floornav/foxglove/internal/ws_protocol.h"
#include "fuzz_entries.h"

namespace floornav::fuzz {
namespace {

using foxglove::WsChannel;
namespace ws = foxglove::ws;

// The server's limit on one client message (WsServerOptions::max_client_message_bytes).
const std::size_t kMaxMessageBytes = foxglove::WsServerOptions{}.max_client_message_bytes;

struct Server {
  std::vector<WsChannel> channels = {{1, "/map", "json", "foxglove.Grid", "{}", "jsonschema"},
                                     {2, "/odom", "json", "foxglove.PoseInFrame", "{}", "x"},
                                     {7, "/log", "json", "foxglove.Log", "{}", "jsonschema"}};
  std::vector<std::string> client_topics = foxglove::WsServerOptions{}.client_topics;
  ws::ClientState client;
  std::map<std::uint32_t, int> subscribers;  // as the server counts them

  bool IsChannel(std::uint32_t id) const {
    for (const auto& c : channels) {
      if (c.id == id) return true;
    }
    return false;
  }

  void Apply(const ws::Decoded& d) {
    for (const auto& [channel, delta] : d.subscribers) {
      FLOORNAV_CHECK(delta == 1 || delta == -1);
      FLOORNAV_CHECK(IsChannel(channel));
      subscribers[channel] += delta;
      FLOORNAV_CHECK(subscribers[channel] == 0 || subscribers[channel] == 1);
    }
    for (const auto& [channel, count] : subscribers) {
      FLOORNAV_CHECK(count == static_cast<int>(client.subscription_of_channel.count(channel)));
    }
    for (const auto& [channel, sub] : client.subscription_of_channel) {
      FLOORNAV_CHECK(IsChannel(channel));
    }
    for (const auto& [id, advertised] : client.advertised)
      FLOORNAV_CHECK(IsClientTopic(advertised));
    for (const auto& status : d.statuses) {
      FLOORNAV_CHECK(status.level >= ws::kInfo && status.level <= ws::kError);
      FLOORNAV_CHECK(!status.message.empty());
      // The server sends it with nlohmann's dump, which throws on text that is not UTF-8.
      const std::string text = nlohmann::json{{"op", "status"}, {"message", status.message}}.dump();
      FLOORNAV_CHECK(!text.empty());
    }
    if (d.message) {
      FLOORNAV_CHECK(IsClientTopic(*d.message));
      CheckGoal(d.message->payload);
    }
  }

  bool IsClientTopic(const foxglove::WsClientMessage& m) const {
    for (const auto& t : client_topics) {
      if (t == m.topic) return true;
    }
    return false;
  }

  static void CheckGoal(std::string_view payload) {
    const auto goal = foxglove::DecodeGoal(payload);
    if (goal) {
      FLOORNAV_CHECK(std::isfinite(goal->x) && std::isfinite(goal->y));
      FLOORNAV_CHECK(std::isfinite(goal->yaw_rad));
    } else {
      FLOORNAV_CHECK(goal.error().code == ErrorCode::kParse ||
                     goal.error().code == ErrorCode::kInvalidArgument);
    }
  }

  void Handle(const ws::FrameMessage& m) {
    FLOORNAV_CHECK(m.payload.size() <= kMaxMessageBytes);
    switch (m.kind) {
      case ws::FrameMessage::kText:
        Apply(ws::DecodeClientText(m.payload, channels, client_topics, client));
        break;
      case ws::FrameMessage::kBinary:
        Apply(ws::DecodeClientBinary(m.payload, client));
        break;
      case ws::FrameMessage::kClose:
        FLOORNAV_CHECK(m.payload.size() <= 125);
        FLOORNAV_CHECK(m.close_reason.size() + 2 <= m.payload.size() || m.close_reason.empty());
        break;
      default:  // ping, pong: answered by websocketpp, no payload over 125 bytes
        FLOORNAV_CHECK(m.payload.size() <= 125);
        break;
    }
  }
};

}  // namespace

int FuzzFoxgloveWs(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest = AsText(data + 1, size - 1);
  Server server;
  switch (data[0] % 4) {
    case 0: {
      ws::FrameDecoder decoder(kMaxMessageBytes);
      const std::size_t split = std::min<std::size_t>(data[0] / 4, rest.size());
      std::string error;
      for (const std::string_view read : {rest.substr(0, split), rest.substr(split)}) {
        std::vector<ws::FrameMessage> messages;
        const bool ok = decoder.Consume(read, messages, &error);
        FLOORNAV_CHECK(ok != decoder.failed());
        if (!ok) FLOORNAV_CHECK(!error.empty());
        for (const auto& m : messages) server.Handle(m);
      }
      break;
    }
    case 1:
      server.Apply(
          ws::DecodeClientText(rest, server.channels, server.client_topics, server.client));
      break;
    case 2:
      server.Apply(
          ws::DecodeClientText(R"({"op":"advertise","channels":[{"id":1,"topic":"/goal"}]})",
                               server.channels, server.client_topics, server.client));
      FLOORNAV_CHECK(server.client.advertised.size() == 1);
      server.Apply(ws::DecodeClientBinary(rest, server.client));
      break;
    default:
      Server::CheckGoal(rest);
      break;
  }
  return 0;
}

}  // namespace floornav::fuzz
