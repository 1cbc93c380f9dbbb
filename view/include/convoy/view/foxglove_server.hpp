#pragma once
// A server of the Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1, the protocol
// Foxglove and Lichtblick connect to): it advertises a fixed set of channels, streams the
// messages of those a client subscribed to (binary Message Data frames), and answers plain
// HTTP GETs on the same port with built-in files (the view page). Built on Boost.Beast; all
// network work runs on one thread of its own.
//
// What it implements of the protocol: serverInfo (no optional capabilities), advertise,
// subscribe, unsubscribe, status (for a bad request), Message Data; and a per-channel history
// replayed to late subscribers (Channel::history). A client that does not
// offer the subprotocol is refused (HTTP 400). A slow client does not slow the caller: each
// client's queue holds at most kMaxQueuedFrames frames, and data frames beyond are dropped and
// counted. What anyone who can reach the port may take is bounded: at most kMaxConnections TCP
// connections at once (one more is answered HTTP 503 and closed), of them at most kMaxClients
// WebSocket clients (one more is refused with HTTP 503), each with at most kMaxSubscriptions
// subscriptions (one more is refused with a status message).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace convoy::view {

inline constexpr char kSubprotocol[] = "foxglove.websocket.v1";
inline constexpr std::size_t kMaxQueuedFrames = 256;
inline constexpr std::size_t kMaxPendingWork = 1024;  // Publish/Post items not yet run
inline constexpr std::size_t kMaxConnections = 64;    // open TCP connections, HTTP or WebSocket
inline constexpr std::size_t kMaxClients = 16;        // WebSocket clients
inline constexpr std::size_t kMaxSubscriptions = 64;  // per client

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         // e.g. "json"
  std::string schema_name;      // e.g. "foxglove.SceneUpdate"
  std::string schema;           // a JSON Schema for "json"
  std::string schema_encoding;  // e.g. "jsonschema"
  // The last `history` messages of the channel are kept and sent to each new subscriber at
  // once (a viewer that connects late still sees the run's events, or the latest state).
  std::size_t history = 0;
};

struct Asset {
  std::string content_type;  // e.g. "text/html; charset=utf-8"
  std::string body;
};

struct ServerStats {
  std::uint64_t clients_now = 0;
  std::uint64_t clients_total = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;       // data frames a slow client's full queue had no room for
  std::uint64_t connections_refused = 0;  // beyond kMaxConnections, or clients beyond kMaxClients
};

class FoxgloveServer {
 public:
  // Binds address:port (port 0: any free one) and starts serving. Throws std::runtime_error
  // naming address:port and the cause (e.g. "Address already in use") if it cannot listen.
  FoxgloveServer(const std::string& address, std::uint16_t port, std::string name,
                 std::vector<Channel> channels, std::map<std::string, Asset> assets);
  ~FoxgloveServer();  // closes every connection and joins the network thread
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  // Sends a message on a channel to every client subscribed to it. Thread-safe; never blocks
  // on the network (the message is handed to the network thread).
  void Publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload);
  // Runs `work` on the network thread (e.g. the serialisation of what it then publishes, off
  // the caller's thread). Thread-safe, never blocks; dropped (and counted) while more than
  // kMaxPendingWork items wait.
  void Post(std::function<void()> work);

  std::uint16_t port() const;  // the bound port
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace convoy::view
