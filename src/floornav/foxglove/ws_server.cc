// Built as C++17 (websocketpp 0.8 does not compile as C++20): standard library, asio,
// websocketpp and nlohmann_json only.
#include "floornav/foxglove/ws_server.h"

#include "floornav/foxglove/internal/ws_protocol.h"

#define ASIO_STANDALONE
#include <atomic>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace floornav::foxglove {
namespace {

using nlohmann::json;
using Endpoint = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kMessageData = 0x01;  // server -> client

void PutLe(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::string HostOf(const std::string& host_header) {
  if (!host_header.empty() && host_header.front() == '[') {
    const auto end = host_header.find(']');
    return host_header.substr(1, end == std::string::npos ? std::string::npos : end - 1);
  }
  return host_header.substr(0, host_header.find(':'));
}

bool QueryHasToken(const std::string& query, const std::string& token) {
  std::size_t at = 0;
  while (at <= query.size()) {
    const std::size_t end = std::min(query.find('&', at), query.size());
    if (query.compare(at, end - at, "token=" + token) == 0 && end - at == token.size() + 6) {
      return true;
    }
    at = end + 1;
  }
  return false;
}

// Per connection: its subscriptions and the channels it advertised.
using Client = ws::ClientState;

}  // namespace

bool IsLoopback(std::string_view address) {
  return address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

struct WsServer::Impl {
  WsServerOptions options;
  std::vector<WsChannel> channels;
  ClientMessageHandler on_client_message;
  Endpoint endpoint;
  std::thread thread;
  int port = 0;
  std::string session_id;

  // Touched on the network thread only.
  std::map<Handle, Client, std::owner_less<Handle>> clients;

  // Read by publishers: channel -> number of subscribers (under mutex).
  mutable std::mutex mutex;
  std::map<std::uint32_t, int> subscribers;
  std::atomic<std::size_t> pending{0};
  std::atomic<std::uint64_t> sent{0}, dropped{0}, client_messages{0};
  std::atomic<int> client_count{0};
  std::atomic<bool> stopped{false};

  void Send(Handle h, const std::string& text) {
    websocketpp::lib::error_code ec;
    endpoint.send(h, text, websocketpp::frame::opcode::text, ec);
  }
  void Status(Handle h, int level, const std::string& message) {
    Send(h, json{{"op", "status"}, {"level", level}, {"message", message}}.dump());
  }
  void CountSubscriber(std::uint32_t channel, int delta) {
    std::lock_guard lock(mutex);
    subscribers[channel] += delta;
  }

  bool Validate(Handle h);
  void OnOpen(Handle h);
  void OnClose(Handle h);
  void OnMessage(Handle h, Endpoint::message_ptr message);
  void OnText(Handle h, Client& client, const std::string& text);
  void OnBinary(Handle h, Client& client, const std::string& bytes);
  // Sends the statuses and counts the subscriptions a decoded message asks for.
  void Apply(Handle h, const ws::Decoded& decoded);
  void Deliver(std::uint32_t channel, std::uint64_t timestamp_ns,
               const std::shared_ptr<const std::string>& payload);
};

bool WsServer::Impl::Validate(Handle h) {
  auto con = endpoint.get_con_from_hdl(h);
  const auto& protocols = con->get_requested_subprotocols();
  if (std::find(protocols.begin(), protocols.end(), kSubprotocol) == protocols.end()) {
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }
  if (!options.token.empty()) {
    if (!QueryHasToken(con->get_uri()->get_query(), options.token)) {
      con->set_status(websocketpp::http::status_code::unauthorized);
      return false;
    }
  } else if (!IsLoopback(HostOf(con->get_request_header("Host")))) {
    con->set_status(websocketpp::http::status_code::forbidden);  // DNS rebinding
    return false;
  }
  websocketpp::lib::error_code ec;
  con->select_subprotocol(kSubprotocol, ec);
  return !ec;
}

void WsServer::Impl::OnOpen(Handle h) {
  clients[h];
  ++client_count;
  Send(h, json{{"op", "serverInfo"},
               {"name", options.name},
               {"capabilities", json::array({"clientPublish"})},
               {"supportedEncodings", json::array({"json"})},
               {"metadata", json::object()},
               {"sessionId", session_id}}
              .dump());
  json list = json::array();
  for (const auto& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  Send(h, json{{"op", "advertise"}, {"channels", list}}.dump());
}

void WsServer::Impl::OnClose(Handle h) {
  const auto it = clients.find(h);
  if (it == clients.end()) return;
  for (const auto& [channel, sub] : it->second.subscription_of_channel)
    CountSubscriber(channel, -1);
  clients.erase(it);
  --client_count;
}

void WsServer::Impl::OnMessage(Handle h, Endpoint::message_ptr message) {
  const auto it = clients.find(h);
  if (it == clients.end()) return;
  if (message->get_opcode() == websocketpp::frame::opcode::text) {
    OnText(h, it->second, message->get_payload());
  } else {
    OnBinary(h, it->second, message->get_payload());
  }
}

void WsServer::Impl::Apply(Handle h, const ws::Decoded& decoded) {
  for (const auto& [channel, delta] : decoded.subscribers) CountSubscriber(channel, delta);
  for (const auto& status : decoded.statuses) Status(h, status.level, status.message);
}

void WsServer::Impl::OnText(Handle h, Client& client, const std::string& text) {
  Apply(h, ws::DecodeClientText(text, channels, options.client_topics, client));
}

void WsServer::Impl::OnBinary(Handle h, Client& client, const std::string& bytes) {
  const ws::Decoded decoded = ws::DecodeClientBinary(bytes, client);
  Apply(h, decoded);
  if (!decoded.message) return;
  ++client_messages;
  if (on_client_message) on_client_message(*decoded.message);
}

void WsServer::Impl::Deliver(std::uint32_t channel, std::uint64_t timestamp_ns,
                             const std::shared_ptr<const std::string>& payload) {
  for (auto& [h, client] : clients) {
    const auto sub = client.subscription_of_channel.find(channel);
    if (sub == client.subscription_of_channel.end()) continue;
    websocketpp::lib::error_code ec;
    auto con = endpoint.get_con_from_hdl(h, ec);
    if (ec || con->get_state() != websocketpp::session::state::open) continue;
    if (con->get_buffered_amount() + payload->size() > options.max_client_backlog_bytes) {
      ++dropped;  // a slow client: it misses this message, the others do not wait
      continue;
    }
    std::string frame;
    frame.reserve(13 + payload->size());
    frame.push_back(static_cast<char>(kMessageData));
    PutLe(frame, sub->second, 4);
    PutLe(frame, timestamp_ns, 8);
    frame.append(*payload);
    con->send(frame, websocketpp::frame::opcode::binary);
    ++sent;
  }
}

WsServer::WsServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WsServer::~WsServer() { Stop(); }

std::unique_ptr<WsServer> WsServer::Start(WsServerOptions options, std::vector<WsChannel> channels,
                                          ClientMessageHandler on_client_message,
                                          std::string* error) {
  auto fail = [&](std::string message) -> std::unique_ptr<WsServer> {
    if (error) *error = std::move(message);
    return nullptr;
  };
  if (options.port < 0 || options.port > 65535) return fail("port must be in [0, 65535]");
  if (!IsLoopback(options.bind_address) && options.token.size() < 8) {
    return fail("binding to " + options.bind_address +
                " (not the loopback) requires a token of at least 8 characters");
  }
  for (char c : options.token) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') {
      return fail("the token may hold only letters, digits, '-' and '_'");
    }
  }
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  impl->channels = std::move(channels);
  impl->on_client_message = std::move(on_client_message);
  std::random_device rd;
  impl->session_id = std::to_string(rd()) + std::to_string(rd());
  Impl* m = impl.get();
  Endpoint& e = m->endpoint;
  e.clear_access_channels(websocketpp::log::alevel::all);
  e.clear_error_channels(websocketpp::log::elevel::all);
  e.set_max_message_size(m->options.max_client_message_bytes);
  websocketpp::lib::error_code ec;
  e.init_asio(ec);
  if (ec) return fail("asio: " + ec.message());
  e.set_reuse_addr(true);
  e.set_validate_handler([m](Handle h) { return m->Validate(h); });
  e.set_open_handler([m](Handle h) { m->OnOpen(h); });
  e.set_close_handler([m](Handle h) { m->OnClose(h); });
  e.set_fail_handler([m](Handle h) { m->OnClose(h); });
  e.set_message_handler([m](Handle h, Endpoint::message_ptr msg) { m->OnMessage(h, msg); });
  const std::string address =
      m->options.bind_address == "localhost" ? "127.0.0.1" : m->options.bind_address;
  asio::error_code aec;
  const auto ip = asio::ip::make_address(address, aec);
  if (aec) return fail("not an IP address: " + m->options.bind_address);
  e.listen(asio::ip::tcp::endpoint(ip, static_cast<unsigned short>(m->options.port)), ec);
  if (ec)
    return fail("cannot listen on " + m->options.bind_address + ":" +
                std::to_string(m->options.port) + ": " + ec.message());
  e.start_accept(ec);
  if (ec) return fail("cannot accept: " + ec.message());
  m->port = e.get_local_endpoint(aec).port();
  m->thread = std::thread([m] { m->endpoint.run(); });
  return std::unique_ptr<WsServer>(new WsServer(std::move(impl)));
}

int WsServer::port() const { return impl_->port; }

std::string WsServer::Url() const {
  const std::string& a = impl_->options.bind_address;
  const std::string host = a.find(':') != std::string::npos ? "[" + a + "]" : a;
  std::string url = "ws://" + host + ":" + std::to_string(impl_->port);
  if (!impl_->options.token.empty()) url += "/?token=" + impl_->options.token;
  return url;
}

bool WsServer::HasSubscribers(std::uint32_t channel_id) const {
  std::lock_guard lock(impl_->mutex);
  const auto it = impl_->subscribers.find(channel_id);
  return it != impl_->subscribers.end() && it->second > 0;
}

void WsServer::Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns,
                       std::string_view payload) {
  Impl& m = *impl_;
  if (m.stopped || !HasSubscribers(channel_id)) return;
  // The network thread's queue is bounded too: a burst beyond it is dropped, not queued.
  if (m.pending.fetch_add(1) >= m.options.max_pending_publishes) {
    --m.pending;
    ++m.dropped;
    return;
  }
  auto shared = std::make_shared<const std::string>(payload);
  asio::post(m.endpoint.get_io_service(), [&m, channel_id, timestamp_ns, shared] {
    --m.pending;
    m.Deliver(channel_id, timestamp_ns, shared);
  });
}

WsStats WsServer::Stats() const {
  return WsStats{impl_->sent, impl_->dropped, impl_->client_messages, impl_->client_count};
}

void WsServer::Stop() {
  Impl& m = *impl_;
  if (m.stopped.exchange(true)) return;
  asio::post(m.endpoint.get_io_service(), [&m] {
    websocketpp::lib::error_code ec;
    m.endpoint.stop_listening(ec);
    for (auto& [h, client] : m.clients) {
      m.endpoint.close(h, websocketpp::close::status::going_away, "server stopping", ec);
    }
  });
  // Closing handshakes finish on their own; a client that does not answer is cut after 1 s.
  for (int i = 0; i < 100 && m.client_count > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  m.endpoint.stop();
  if (m.thread.joinable()) m.thread.join();
}

}  // namespace floornav::foxglove
