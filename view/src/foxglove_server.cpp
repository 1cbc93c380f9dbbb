#include "convoy/view/foxglove_server.hpp"

// Before Boost 1.74's asio, whose awaitable.hpp uses std::exchange without including it.
#include <utility>

#include <array>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>

namespace convoy::view {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = nlohmann::json;

constexpr std::uint8_t kMessageDataOpcode = 0x01;  // binary: Message Data
constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;

void PutLittleEndian(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

class Session;

// What the sessions share; touched on the network thread only, but for the atomics.
struct Shared {
  std::string name;
  std::vector<Channel> channels;
  std::map<std::string, Asset> assets;
  std::set<std::shared_ptr<Session>> sessions;
  // Channel id -> its last Channel::history messages (timestamp, payload).
  std::map<std::uint32_t, std::deque<std::pair<std::uint64_t, std::string>>> history;
  std::atomic<std::uint64_t> clients_now{0}, clients_total{0}, frames_sent{0}, frames_dropped{0};
  std::atomic<std::uint64_t> connections_refused{0};
  std::size_t connections_now = 0;  // Sessions alive (HTTP or WebSocket)
  std::size_t upgrading_now = 0;    // WebSocket handshakes under way (not yet clients)
  std::size_t refused_now = 0;      // refused connections still closing (RefusedConnection)

  const Channel* FindChannel(std::uint32_t id) const {
    for (const Channel& channel : channels) {
      if (channel.id == id) return &channel;
    }
    return nullptr;
  }

  void Remember(std::uint32_t channel_id, std::uint64_t timestamp_ns, const std::string& payload) {
    const Channel* channel = FindChannel(channel_id);
    if (channel == nullptr || channel->history == 0) return;
    auto& kept = history[channel_id];
    kept.emplace_back(timestamp_ns, payload);
    while (kept.size() > channel->history) kept.pop_front();
  }
};

// One TCP connection: HTTP requests until it upgrades to a WebSocket with our subprotocol.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, Shared& shared) : http_(std::move(socket)), shared_(shared) {
    ++shared_.connections_now;
  }
  ~Session() {
    --shared_.connections_now;
    if (upgrading_) --shared_.upgrading_now;
  }

  void Start() { ReadRequest(); }

  // Message Data for every subscription of this client to channel_id.
  void Deliver(std::uint32_t channel_id, std::uint64_t timestamp_ns, const std::string& payload) {
    for (const auto& [subscription_id, subscribed_channel] : subscriptions_) {
      if (subscribed_channel == channel_id) SendData(subscription_id, timestamp_ns, payload);
    }
  }

  // A close frame once every queued frame is written (the run's last tick included).
  void Close() {
    close_when_drained_ = true;
    if (queue_.empty()) CloseNow();
  }

 private:
  void ReadRequest() {
    request_ = {};
    http_.expires_after(std::chrono::seconds(30));
    http::async_read(http_, buffer_, request_,
                     [self = shared_from_this()](beast::error_code error, std::size_t) {
                       if (!error) self->OnRequest();
                     });
  }

  void OnRequest() {
    if (websocket::is_upgrade(request_)) {
      const std::string offered(request_[http::field::sec_websocket_protocol]);
      if (offered.find(kSubprotocol) == std::string::npos) {
        Respond(http::status::bad_request, "text/plain",
                std::string("convoy view speaks the Foxglove WebSocket protocol: connect with "
                            "the subprotocol ") +
                    kSubprotocol + " (offered: '" + offered + "')\n",
                /*keep_alive=*/false);
        return;
      }
      if (shared_.clients_now + shared_.upgrading_now >= kMaxClients) {
        ++shared_.connections_refused;
        Respond(http::status::service_unavailable, "text/plain",
                "convoy view: " + std::to_string(kMaxClients) +
                    " clients are connected, the most it serves; try again when one has left\n",
                /*keep_alive=*/false);
        return;
      }
      upgrading_ = true;
      ++shared_.upgrading_now;
      ws_.emplace(std::move(http_));
      beast::get_lowest_layer(*ws_).expires_never();
      ws_->set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
      ws_->set_option(websocket::stream_base::decorator([](websocket::response_type& response) {
        response.set(http::field::sec_websocket_protocol, kSubprotocol);
        response.set(http::field::server, "convoy view");
      }));
      ws_->read_message_max(kMaxClientMessageBytes);
      ws_->async_accept(request_, [self = shared_from_this()](beast::error_code error) {
        if (!error) self->OnAccept();
      });
      return;
    }
    const std::string target(request_.target());
    const std::string path = target.substr(0, target.find('?'));
    const auto asset = shared_.assets.find(path == "/" ? "/index.html" : path);
    if (request_.method() != http::verb::get || asset == shared_.assets.end()) {
      Respond(http::status::not_found, "text/plain", "not found: " + path + "\n");
      return;
    }
    Respond(http::status::ok, asset->second.content_type, asset->second.body);
  }

  void Respond(http::status status, const std::string& content_type, std::string body,
               bool keep_alive = true) {
    auto response = std::make_shared<http::response<http::string_body>>(status, request_.version());
    response->set(http::field::server, "convoy view");
    response->set(http::field::content_type, content_type);
    response->set(http::field::cache_control, "no-store");
    response->keep_alive(keep_alive && request_.keep_alive());
    response->body() = std::move(body);
    response->prepare_payload();
    http::async_write(http_, *response,
                      [self = shared_from_this(), response](beast::error_code error, std::size_t) {
                        if (error) return;
                        if (response->keep_alive()) {
                          self->ReadRequest();
                        } else {
                          beast::error_code ignored;
                          self->http_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                        }
                      });
  }

  void OnAccept() {
    upgrading_ = false;
    --shared_.upgrading_now;
    shared_.sessions.insert(shared_from_this());
    ++shared_.clients_now;
    ++shared_.clients_total;
    accepted_ = true;
    Json info{{"op", "serverInfo"},
              {"name", shared_.name},
              {"capabilities", Json::array()},
              {"sessionId", std::to_string(shared_.clients_total.load())}};
    Send(false, info.dump(), false);
    Json channels = Json::array();
    for (const Channel& channel : shared_.channels) {
      channels.push_back({{"id", channel.id},
                          {"topic", channel.topic},
                          {"encoding", channel.encoding},
                          {"schemaName", channel.schema_name},
                          {"schema", channel.schema},
                          {"schemaEncoding", channel.schema_encoding}});
    }
    Send(false, Json{{"op", "advertise"}, {"channels", channels}}.dump(), false);
    ReadMessage();
  }

  void ReadMessage() {
    ws_->async_read(incoming_, [self = shared_from_this()](beast::error_code error, std::size_t) {
      if (error) {
        self->Forget();
        return;
      }
      self->OnMessage();
      self->ReadMessage();
    });
  }

  void Status(int level, const std::string& message) {
    Send(false, Json{{"op", "status"}, {"level", level}, {"message", message}}.dump(), false);
  }

  // subscribe / unsubscribe; anything else gets a status message, never a disconnect.
  void OnMessage() {
    const std::string text = beast::buffers_to_string(incoming_.data());
    incoming_.consume(incoming_.size());
    if (!ws_->got_text()) {
      Status(2, "binary client messages are not supported (no clientPublish capability)");
      return;
    }
    const Json message = Json::parse(text, nullptr, false);
    if (message.is_discarded() || !message.is_object() || !message.contains("op") ||
        !message["op"].is_string()) {
      Status(2, "not a JSON object with a string field op: " + text.substr(0, 200));
      return;
    }
    const std::string op = message["op"].get<std::string>();
    if (op == "subscribe" && message.contains("subscriptions") &&
        message["subscriptions"].is_array()) {
      for (const Json& entry : message["subscriptions"]) {
        if (!entry.is_object() || !entry.contains("id") || !entry.contains("channelId") ||
            !entry["id"].is_number_unsigned() || !entry["channelId"].is_number_unsigned()) {
          Status(2, "subscribe: each subscription needs unsigned id and channelId");
          continue;
        }
        const auto id = entry["id"].get<std::uint64_t>();
        const auto channel = entry["channelId"].get<std::uint64_t>();
        if (id > UINT32_MAX || channel > UINT32_MAX ||
            shared_.FindChannel(static_cast<std::uint32_t>(channel)) == nullptr) {
          Status(1, "subscribe: no channel " + std::to_string(channel));
        } else if (subscriptions_.count(static_cast<std::uint32_t>(id)) != 0) {
          Status(1, "subscribe: subscription id " + std::to_string(id) + " is in use");
        } else if (subscriptions_.size() >= kMaxSubscriptions) {
          Status(2, "subscribe: subscription id " + std::to_string(id) + " refused: at most " +
                        std::to_string(kMaxSubscriptions) + " subscriptions per client");
        } else {
          subscriptions_[static_cast<std::uint32_t>(id)] = static_cast<std::uint32_t>(channel);
          for (const auto& [timestamp_ns, payload] :
               shared_.history[static_cast<std::uint32_t>(channel)]) {
            SendData(static_cast<std::uint32_t>(id), timestamp_ns, payload);
          }
        }
      }
    } else if (op == "unsubscribe" && message.contains("subscriptionIds") &&
               message["subscriptionIds"].is_array()) {
      for (const Json& id : message["subscriptionIds"]) {
        if (id.is_number_unsigned()) subscriptions_.erase(id.get<std::uint32_t>());
      }
    } else {
      Status(1, "unsupported op '" + op + "' (this server streams only: subscribe, unsubscribe)");
    }
  }

  void SendData(std::uint32_t subscription_id, std::uint64_t timestamp_ns,
                const std::string& payload) {
    std::string frame;
    frame.reserve(13 + payload.size());
    frame.push_back(static_cast<char>(kMessageDataOpcode));
    PutLittleEndian(frame, subscription_id, 4);
    PutLittleEndian(frame, timestamp_ns, 8);
    frame += payload;
    Send(true, std::move(frame), true);
  }

  void Send(bool binary, std::string frame, bool is_data) {
    if (!ws_ || closing_) return;
    if (is_data && queue_.size() >= kMaxQueuedFrames) {
      ++shared_.frames_dropped;
      return;
    }
    queue_.emplace_back(binary, std::move(frame));
    if (queue_.size() == 1) WriteNext();
  }

  void WriteNext() {
    ws_->binary(queue_.front().first);
    ws_->async_write(asio::buffer(queue_.front().second),
                     [self = shared_from_this()](beast::error_code error, std::size_t) {
                       if (error) {
                         self->Forget();
                         return;
                       }
                       ++self->shared_.frames_sent;
                       self->queue_.pop_front();
                       if (!self->queue_.empty()) {
                         self->WriteNext();
                       } else if (self->close_when_drained_) {
                         self->CloseNow();
                       }
                     });
  }

  void CloseNow() {
    if (ws_ && ws_->is_open()) {
      ws_->async_close(websocket::close_code::going_away,
                       [self = shared_from_this()](beast::error_code) { self->Forget(); });
    } else {
      Forget();
    }
  }

  void Forget() {
    closing_ = true;
    if (accepted_) {
      accepted_ = false;
      --shared_.clients_now;
    }
    shared_.sessions.erase(shared_from_this());
  }

  beast::tcp_stream http_;
  std::optional<websocket::stream<beast::tcp_stream>> ws_;
  beast::flat_buffer buffer_;
  beast::flat_buffer incoming_;
  http::request<http::string_body> request_;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;  // subscription id -> channel id
  std::deque<std::pair<bool, std::string>> queue_;        // (binary, frame)
  bool accepted_ = false;
  bool upgrading_ = false;  // counted in shared_.upgrading_now
  bool closing_ = false;
  bool close_when_drained_ = false;
  Shared& shared_;
};

// A connection beyond kMaxConnections: answered HTTP 503, then closed the lingering way. It reads
// and discards what the peer sends until the peer closes (at most kLingerS): closing with the
// peer's request still unread would reset the connection, and a reset can discard the answer
// before the peer has read it.
class RefusedConnection : public std::enable_shared_from_this<RefusedConnection> {
 public:
  static constexpr std::chrono::seconds kLinger{2};

  RefusedConnection(tcp::socket socket, Shared& shared)
      : socket_(std::move(socket)), timer_(socket_.get_executor()), shared_(shared) {
    ++shared_.refused_now;
  }
  ~RefusedConnection() { --shared_.refused_now; }

  void Start() {
    static const std::string kAnswer = [] {
      const std::string body = "convoy view: too many connections at once; try again later\n";
      return "HTTP/1.1 503 Service Unavailable\r\nServer: convoy view\r\nContent-Type: "
             "text/plain\r\nConnection: close\r\nContent-Length: " +
             std::to_string(body.size()) + "\r\n\r\n" + body;
    }();
    timer_.expires_after(kLinger);
    timer_.async_wait([self = shared_from_this()](beast::error_code) {
      beast::error_code ignored;
      self->socket_.close(ignored);
    });
    asio::async_write(socket_, asio::buffer(kAnswer),
                      [self = shared_from_this()](beast::error_code error, std::size_t) {
                        if (error) return self->Done();
                        beast::error_code ignored;
                        self->socket_.shutdown(tcp::socket::shutdown_send, ignored);
                        self->Drain();
                      });
  }

 private:
  void Drain() {
    socket_.async_read_some(asio::buffer(sink_),
                            [self = shared_from_this()](beast::error_code error, std::size_t) {
                              if (error) return self->Done();  // the peer closed, or the timer
                              self->Drain();
                            });
  }
  void Done() {
    timer_.cancel();
    beast::error_code ignored;
    socket_.close(ignored);
  }

  tcp::socket socket_;
  asio::steady_timer timer_;
  std::array<char, 512> sink_{};
  Shared& shared_;
};

}  // namespace

struct FoxgloveServer::Impl {
  // Before io: destroying io destroys the handlers it still holds, and with them the last
  // references to their Sessions, whose destructors count down in shared.
  Shared shared;
  asio::io_context io{1};
  tcp::acceptor acceptor{io};
  asio::steady_timer retry{io};  // after a failed accept
  std::atomic<std::size_t> pending_work{0};
  std::uint16_t port = 0;
  std::thread thread;

  void Accept() {
    acceptor.async_accept([this](beast::error_code error, tcp::socket socket) {
      if (error) {
        // Out of file descriptors (EMFILE) and the like: the listener stays, so wait a little
        // instead of spinning on the same error.
        if (acceptor.is_open()) {
          retry.expires_after(std::chrono::milliseconds(100));
          retry.async_wait([this](beast::error_code) {
            if (acceptor.is_open()) Accept();
          });
        }
        return;
      }
      if (shared.connections_now >= kMaxConnections) {
        Refuse(std::move(socket));
      } else {
        std::make_shared<Session>(std::move(socket), shared)->Start();
      }
      if (acceptor.is_open()) Accept();
    });
  }

  // One connection too many: HTTP 503, then a lingering close (RefusedConnection).
  void Refuse(tcp::socket socket) {
    ++shared.connections_refused;
    if (shared.refused_now >= kMaxConnections) {  // a flood of them: no answer, closed at once
      beast::error_code ignored;
      socket.close(ignored);
      return;
    }
    std::make_shared<RefusedConnection>(std::move(socket), shared)->Start();
  }
};

FoxgloveServer::FoxgloveServer(const std::string& address, std::uint16_t port, std::string name,
                               std::vector<Channel> channels, std::map<std::string, Asset> assets)
    : impl_(std::make_unique<Impl>()) {
  impl_->shared.name = std::move(name);
  impl_->shared.channels = std::move(channels);
  impl_->shared.assets = std::move(assets);
  const std::string where = address + ":" + std::to_string(port);
  try {
    const tcp::endpoint endpoint(asio::ip::make_address(address), port);
    impl_->acceptor.open(endpoint.protocol());
    impl_->acceptor.set_option(asio::socket_base::reuse_address(true));
    impl_->acceptor.bind(endpoint);
    impl_->acceptor.listen();
    impl_->port = impl_->acceptor.local_endpoint().port();
  } catch (const boost::system::system_error& error) {
    throw std::runtime_error("cannot serve the view on " + where + ": " + error.code().message());
  }
  impl_->Accept();
  impl_->thread = std::thread([this] { impl_->io.run(); });
}

FoxgloveServer::~FoxgloveServer() {
  // Close the listener and every client (a WebSocket close frame), give the closes a moment.
  asio::post(impl_->io, [this] {
    beast::error_code ignored;
    impl_->acceptor.close(ignored);
    impl_->retry.cancel();
    const std::set<std::shared_ptr<Session>> sessions = impl_->shared.sessions;
    for (const std::shared_ptr<Session>& session : sessions) session->Close();
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1000);
  while (impl_->shared.clients_now.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  impl_->io.stop();
  impl_->thread.join();
  impl_->shared.sessions.clear();
}

void FoxgloveServer::Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns,
                             std::string payload) {
  Post([this, channel_id, timestamp_ns, payload = std::move(payload)] {
    impl_->shared.Remember(channel_id, timestamp_ns, payload);
    for (const std::shared_ptr<Session>& session : impl_->shared.sessions) {
      session->Deliver(channel_id, timestamp_ns, payload);
    }
  });
}

void FoxgloveServer::Post(std::function<void()> work) {
  // Work that publishes runs its publishes at once, ahead of anything posted after it (the
  // destructor's closing).
  if (impl_->io.get_executor().running_in_this_thread()) {
    work();
    return;
  }
  if (impl_->pending_work.load() >= kMaxPendingWork) {
    ++impl_->shared.frames_dropped;
    return;
  }
  ++impl_->pending_work;
  asio::post(impl_->io, [this, work = std::move(work)] {
    --impl_->pending_work;
    work();
  });
}

std::uint16_t FoxgloveServer::port() const { return impl_->port; }

ServerStats FoxgloveServer::stats() const {
  ServerStats stats;
  stats.clients_now = impl_->shared.clients_now.load();
  stats.clients_total = impl_->shared.clients_total.load();
  stats.frames_sent = impl_->shared.frames_sent.load();
  stats.frames_dropped = impl_->shared.frames_dropped.load();
  stats.connections_refused = impl_->shared.connections_refused.load();
  return stats;
}

}  // namespace convoy::view
