// convoy::view::FoxgloveServer over real sockets on 127.0.0.1: a taken port is an error naming
// it, plain HTTP GETs get the built-in files (404 otherwise), and a WebSocket upgrade without
// the Foxglove subprotocol is refused. The protocol itself is tested with the reference client
// (@foxglove/ws-protocol) in tests/integration/view_tests.py.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "convoy/view/convoy_view.hpp"
#include "convoy/view/foxglove_server.hpp"

namespace convoy::view {
namespace {

FoxgloveServer MakeServer(std::uint16_t port = 0) {
  return FoxgloveServer("127.0.0.1", port, "test", {{1, "/t", "json", "T", "{}", "jsonschema"}},
                        BuiltInAssets());
}

// Sends `request` to 127.0.0.1:port and returns everything the server answers until it closes.
std::string Exchange(std::uint16_t port, const std::string& request) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    close(fd);
    return "connect failed";
  }
  EXPECT_EQ(send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::string answer;
  char buffer[4096];
  for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, n);
  close(fd);
  return answer;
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

}  // namespace
}  // namespace convoy::view
