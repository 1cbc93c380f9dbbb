// convoy::view::FoxgloveServer over real sockets on 127.0.0.1: a taken port is an error naming
// it, plain HTTP GETs get the built-in files (404 otherwise), a WebSocket upgrade without the
// Foxglove subprotocol is refused, and what anyone reaching the port may hold is bounded
// (connections, clients, subscriptions). The protocol itself is tested with the reference client
// (@foxglove/ws-protocol) in tests/integration/view_tests.py.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convoy/view/convoy_view.hpp"
#include "convoy/view/foxglove_server.hpp"

namespace convoy::view {
namespace {

FoxgloveServer MakeServer(std::uint16_t port = 0) {
  return FoxgloveServer("127.0.0.1", port, "test", {{1, "/t", "json", "T", "{}", "jsonschema"}},
                        BuiltInAssets());
}

// Sends `request` to 127.0.0.1:port and returns everything the server answers until it closes.
// A TCP connection to 127.0.0.1:port (receives time out after 5 s); -1 if it failed.
int Connect(std::uint16_t port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

std::string Exchange(std::uint16_t port, const std::string& request) {
  const int fd = Connect(port);
  if (fd < 0) return "connect failed";
  EXPECT_EQ(send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::string answer;
  char buffer[4096];
  for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, n);
  close(fd);
  return answer;
}

const std::string kUpgrade =
    "GET / HTTP/1.1\r\nHost: x\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
    "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
    "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";

// Sends the WebSocket upgrade with the Foxglove subprotocol on fd and returns the server's HTTP
// answer head (up to the blank line).
std::string Upgrade(int fd) {
  EXPECT_EQ(send(fd, kUpgrade.data(), kUpgrade.size(), 0), static_cast<ssize_t>(kUpgrade.size()));
  std::string head;
  char c = 0;
  while (head.find("\r\n\r\n") == std::string::npos && recv(fd, &c, 1, 0) == 1) head += c;
  return head;
}

bool ReceiveAll(int fd, char* into, std::size_t size) {
  for (std::size_t got = 0; got < size;) {
    const ssize_t n = recv(fd, into + got, size - got, 0);
    if (n <= 0) return false;
    got += static_cast<std::size_t>(n);
  }
  return true;
}

// One unfragmented frame from the server (unmasked, RFC 6455 5.2): its payload; empty when the
// connection ended or timed out.
std::string ReceiveFrame(int fd) {
  unsigned char head[2];
  if (!ReceiveAll(fd, reinterpret_cast<char*>(head), 2)) return "";
  std::uint64_t size = head[1] & 0x7F;
  const int extended = size == 126 ? 2 : size == 127 ? 8 : 0;
  if (extended > 0) {
    unsigned char bytes[8];
    if (!ReceiveAll(fd, reinterpret_cast<char*>(bytes), static_cast<std::size_t>(extended))) {
      return "";
    }
    size = 0;
    for (int i = 0; i < extended; ++i) size = size << 8 | bytes[i];
  }
  std::string payload(size, '\0');
  if (!ReceiveAll(fd, payload.data(), payload.size())) return "";
  return payload;
}

// A client's text frame: masked, as clients must (RFC 6455 5.3), with the all-zero key, which
// leaves the payload as it is.
void SendText(int fd, const std::string& text) {
  std::string frame{static_cast<char>(0x81)};
  if (text.size() < 126) {
    frame += static_cast<char>(0x80 | text.size());
  } else {
    frame += static_cast<char>(0x80 | 126);
    frame += static_cast<char>(text.size() >> 8);
    frame += static_cast<char>(text.size() & 0xFF);
  }
  frame += std::string(4, '\0') + text;
  EXPECT_EQ(send(fd, frame.data(), frame.size(), 0), static_cast<ssize_t>(frame.size()));
}

TEST(FoxgloveServer, ATakenPortIsAnErrorNamingIt) {
  FoxgloveServer first = MakeServer();
  const std::string where = "127.0.0.1:" + std::to_string(first.port());
  try {
    FoxgloveServer second = MakeServer(first.port());
    FAIL() << "a second server bound " << where;
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(where), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("in use"), std::string::npos) << error.what();
  }
}

TEST(FoxgloveServer, PlainGetsAreTheBuiltInPageAndNothingElse) {
  FoxgloveServer server = MakeServer();
  const std::string page =
      Exchange(server.port(), "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(page.rfind("HTTP/1.1 200", 0), 0u) << page.substr(0, 200);
  EXPECT_NE(page.find("text/html"), std::string::npos);
  EXPECT_NE(page.find("<title>convoy view</title>"), std::string::npos);
  const std::string script =
      Exchange(server.port(), "GET /view.js HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_NE(script.find("foxglove.websocket.v1"), std::string::npos);
  const std::string missing =
      Exchange(server.port(), "GET /etc/passwd HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(missing.rfind("HTTP/1.1 404", 0), 0u) << missing.substr(0, 200);
}

TEST(FoxgloveServer, AWebSocketWithoutTheFoxgloveSubprotocolIsRefused) {
  FoxgloveServer server = MakeServer();
  const std::string answer = Exchange(server.port(),
                                      "GET / HTTP/1.1\r\nHost: x\r\nConnection: Upgrade\r\n"
                                      "Upgrade: websocket\r\nSec-WebSocket-Version: 13\r\n"
                                      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n");
  EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << answer.substr(0, 200);
  EXPECT_NE(answer.find("foxglove.websocket.v1"), std::string::npos);
  EXPECT_EQ(server.stats().clients_total, 0u);
}

// kMaxConnections idle connections (nothing sent: a slow or hostile peer) take every place; one
// more is answered 503 and closed at once, and a place is free again when one of them leaves.
TEST(FoxgloveServer, AConnectionBeyondTheMostAtOnceIsAnswered503) {
  FoxgloveServer server = MakeServer();
  std::vector<int> idle;
  for (std::size_t i = 0; i < kMaxConnections; ++i) {
    idle.push_back(Connect(server.port()));
    ASSERT_GE(idle.back(), 0) << "connection " << i;
  }
  const std::string get = "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  const std::string refused = Exchange(server.port(), get);
  EXPECT_EQ(refused.rfind("HTTP/1.1 503", 0), 0u) << refused.substr(0, 200);
  EXPECT_NE(refused.find("too many connections"), std::string::npos) << refused;
  EXPECT_EQ(server.stats().connections_refused, 1u);
  close(idle.back());
  idle.pop_back();
  std::string page;
  for (int attempt = 0; attempt < 100 && page.rfind("HTTP/1.1 200", 0) != 0; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    page = Exchange(server.port(), get);
  }
  EXPECT_EQ(page.rfind("HTTP/1.1 200", 0), 0u) << page.substr(0, 200);
  for (const int fd : idle) close(fd);
}

// kMaxClients WebSocket clients; one more is refused with 503 naming the limit. A client's
// subscriptions beyond kMaxSubscriptions are refused with a status message.
TEST(FoxgloveServer, ClientsAndSubscriptionsBeyondTheirMostAreRefused) {
  FoxgloveServer server = MakeServer();
  std::vector<int> clients;
  for (std::size_t i = 0; i < kMaxClients; ++i) {
    clients.push_back(Connect(server.port()));
    ASSERT_GE(clients.back(), 0);
    const std::string head = Upgrade(clients.back());
    ASSERT_EQ(head.rfind("HTTP/1.1 101", 0), 0u) << "client " << i << ": " << head;
  }
  const int one_more = Connect(server.port());
  ASSERT_GE(one_more, 0);
  const std::string head = Upgrade(one_more);
  EXPECT_EQ(head.rfind("HTTP/1.1 503", 0), 0u) << head;
  close(one_more);
  EXPECT_EQ(server.stats().connections_refused, 1u);

  const int client = clients.front();
  const std::string server_info = ReceiveFrame(client), advertise = ReceiveFrame(client);
  ASSERT_NE(server_info.find("serverInfo"), std::string::npos) << server_info;
  ASSERT_NE(advertise.find("advertise"), std::string::npos) << advertise;
  std::string subscribe = R"({"op":"subscribe","subscriptions":[)";
  for (std::size_t id = 0; id <= kMaxSubscriptions; ++id) {
    if (id > 0) subscribe += ',';
    subscribe += R"({"id":)";
    subscribe += std::to_string(id);
    subscribe += R"(,"channelId":1})";
  }
  SendText(client, subscribe + "]}");
  const std::string status = ReceiveFrame(client);
  EXPECT_NE(status.find("\"op\":\"status\""), std::string::npos) << status;
  EXPECT_NE(status.find("subscription id " + std::to_string(kMaxSubscriptions) +
                        " refused: at most " + std::to_string(kMaxSubscriptions)),
            std::string::npos)
      << status;
  for (const int fd : clients) close(fd);
}

}  // namespace
}  // namespace convoy::view
