// Built as C++17 (websocketpp 0.8 does not compile as C++20), like ws_server.cc.
#include "floornav/foxglove/internal/ws_protocol.h"

#define ASIO_STANDALONE
#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <websocketpp/close.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/processors/hybi13.hpp>

namespace floornav::foxglove::ws {
namespace {

using nlohmann::json;

constexpr std::uint8_t kClientMessageData = 0x01;  // client -> server

// A JSON number that is a channel or subscription id: an unsigned integer of 32 bits (a larger
// one would wrap to another id).
bool IsId(const json& v) {
  return v.is_number_unsigned() &&
         v.get<std::uint64_t>() <= std::numeric_limits<std::uint32_t>::max();
}

// A string member, or "" when it is missing or not a string.
std::string StringOr(const json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

Decoded DecodeClientText(std::string_view text, const std::vector<WsChannel>& channels,
                         const std::vector<std::string>& client_topics, ClientState& client) {
  Decoded out;
  auto status = [&out](int level, std::string message) {
    out.statuses.push_back(Status{level, std::move(message)});
  };
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    status(kError, "not a JSON object with an 'op'");
    return out;
  }
  const std::string op = j["op"];
  auto ids = [&](const char* key) {
    std::vector<std::uint32_t> list;
    if (j.contains(key) && j[key].is_array()) {
      for (const auto& v : j[key]) {
        if (IsId(v)) list.push_back(v.get<std::uint32_t>());
      }
    }
    return list;
  };
  auto known = [&channels](std::uint32_t id) {
    return std::any_of(channels.begin(), channels.end(),
                       [id](const WsChannel& c) { return c.id == id; });
  };
  if (op == "subscribe") {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) return out;
    for (const auto& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !IsId(s["id"]) ||
          !IsId(s["channelId"])) {
        status(kError, "subscribe: each subscription needs an id and a channelId");
        continue;
      }
      const auto channel = s["channelId"].get<std::uint32_t>();
      if (!known(channel)) {
        status(kWarning, "subscribe: unknown channel " + std::to_string(channel));
        continue;
      }
      auto [it, added] =
          client.subscription_of_channel.insert_or_assign(channel, s["id"].get<std::uint32_t>());
      if (added) out.subscribers.emplace_back(channel, +1);
    }
  } else if (op == "unsubscribe") {
    for (std::uint32_t sub : ids("subscriptionIds")) {
      for (auto it = client.subscription_of_channel.begin();
           it != client.subscription_of_channel.end();) {
        if (it->second == sub) {
          out.subscribers.emplace_back(it->first, -1);
          it = client.subscription_of_channel.erase(it);
        } else {
          ++it;
        }
      }
    }
  } else if (op == "advertise") {
    if (!j.contains("channels") || !j["channels"].is_array()) return out;
    for (const auto& c : j["channels"]) {
      if (!c.is_object() || !c.contains("id") || !IsId(c["id"]) || !c.contains("topic") ||
          !c["topic"].is_string()) {
        status(kError, "advertise: each channel needs an id and a topic");
        continue;
      }
      const std::string topic = c["topic"];
      if (std::find(client_topics.begin(), client_topics.end(), topic) == client_topics.end()) {
        status(kWarning, "clients may not publish on " + topic);
        continue;
      }
      client.advertised[c["id"].get<std::uint32_t>()] =
          WsClientMessage{topic, StringOr(c, "encoding"), StringOr(c, "schemaName"), std::string()};
    }
  } else if (op == "unadvertise") {
    for (std::uint32_t id : ids("channelIds")) client.advertised.erase(id);
  } else {
    status(kWarning, "unsupported op '" + op + "'");
  }
  return out;
}

Decoded DecodeClientBinary(std::string_view bytes, const ClientState& client) {
  Decoded out;
  if (bytes.size() < 5 || static_cast<std::uint8_t>(bytes[0]) != kClientMessageData) {
    out.statuses.push_back(Status{kError, "unsupported binary message"});
    return out;
  }
  std::uint32_t channel = 0;
  for (int i = 0; i < 4; ++i) {
    channel |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[1 + i])) << (8 * i);
  }
  const auto it = client.advertised.find(channel);
  if (it == client.advertised.end()) {
    out.statuses.push_back(Status{kError, "message on a channel the client did not advertise"});
    return out;
  }
  WsClientMessage m = it->second;
  m.payload = std::string(bytes.substr(5));
  out.message = std::move(m);
  return out;
}

// The server's endpoint type is websocketpp::server<websocketpp::config::asio>: its connections
// decode with this processor, this message manager and this (unused by a server) generator.
struct FrameDecoder::Impl {
  using Config = websocketpp::config::asio;
  using Processor = websocketpp::processor::hybi13<Config>;

  explicit Impl(std::size_t max_message_bytes)
      : processor(false, true, std::make_shared<Config::con_msg_manager_type>(), rng) {
    processor.set_max_message_size(max_message_bytes);
  }

  Config::rng_type rng;
  Processor processor;
  bool failed = false;
  bool closed = false;  // after a close frame the server reads no more messages
};

FrameDecoder::FrameDecoder(std::size_t max_message_bytes)
    : impl_(std::make_unique<Impl>(max_message_bytes)) {}
FrameDecoder::~FrameDecoder() = default;

bool FrameDecoder::failed() const { return impl_->failed; }

bool FrameDecoder::Consume(std::string_view bytes, std::vector<FrameMessage>& out,
                           std::string* error) {
  Impl& m = *impl_;
  if (m.failed || m.closed) return !m.failed;
  // The processor reads through a mutable pointer (it never writes to the input): a copy, as
  // the connection's own read buffer is.
  std::string buffer(bytes);
  auto* data = reinterpret_cast<std::uint8_t*>(buffer.data());
  std::size_t p = 0;
  // The connection's read loop: consume until the bytes are used up, handing on each message.
  while (p < buffer.size()) {
    websocketpp::lib::error_code ec;
    p += m.processor.consume(data + p, buffer.size() - p, ec);
    if (ec) {
      m.failed = true;
      if (error) *error = ec.message();
      return false;
    }
    if (!m.processor.ready()) continue;
    const auto message = m.processor.get_message();
    if (!message) continue;
    FrameMessage f;
    f.payload = message->get_payload();
    switch (message->get_opcode()) {
      case websocketpp::frame::opcode::text:
        f.kind = FrameMessage::kText;
        break;
      case websocketpp::frame::opcode::binary:
        f.kind = FrameMessage::kBinary;
        break;
      case websocketpp::frame::opcode::ping:
        f.kind = FrameMessage::kPing;
        break;
      case websocketpp::frame::opcode::pong:
        f.kind = FrameMessage::kPong;
        break;
      case websocketpp::frame::opcode::close: {
        f.kind = FrameMessage::kClose;
        websocketpp::lib::error_code close_ec;
        f.close_code = websocketpp::close::extract_code(f.payload, close_ec);
        if (!close_ec) f.close_reason = websocketpp::close::extract_reason(f.payload, close_ec);
        if (close_ec) {
          // Answered with a protocol-error close, as the connection does.
          m.failed = true;
          if (error) *error = close_ec.message();
          return false;
        }
        m.closed = true;
        out.push_back(std::move(f));
        return true;
      }
      default:
        m.failed = true;
        if (error) *error = "unknown opcode";
        return false;
    }
    out.push_back(std::move(f));
  }
  return true;
}

}  // namespace floornav::foxglove::ws
