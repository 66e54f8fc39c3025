// Defences against cpp-httplib 0.11.4's flaws (notes/cpp-httplib-0.11.md), each
// shown on the wire with a raw socket: chunked and compressed bodies are refused
// with bounded memory, and no request hidden in a body is ever executed.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

// Sends `request` on a new connection and returns everything the server sends
// back until it closes the connection or 2 s pass.
std::string Exchange(int port, const std::string& request) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  if (::connect(s, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    ::close(s);
    return "connect failed";
  }
  timeval timeout{2, 0};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(s, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  // The server may close before taking everything: a refused write is expected.
  for (std::size_t sent = 0; sent < request.size();) {
    const ssize_t n = ::send(s, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string reply;
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(s, buf, sizeof buf, 0)) > 0) reply.append(buf, static_cast<std::size_t>(n));
  ::close(s);
  return reply;
}

int Responses(const std::string& reply) {
  int count = 0;
  for (std::size_t pos = 0; (pos = reply.find("HTTP/1.1 ", pos)) != std::string::npos; ++pos) {
    ++count;
  }
  return count;
}

// A request that, if the server ever ran it, would answer 200 with the devices.
std::string HiddenGet(const std::string& key) {
  return "GET /v1/devices HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + key + "\r\n\r\n";
}

TEST_F(ServiceTest, ChunkedBodiesAreRefusedBeforeTheyAreRead) {
  config_.max_upload_mb = 1;
  StartService();
  // 3 MB of chunks, over the 1 MB limit that 0.11.4 would not apply to them,
  // with a request hidden behind.
  std::string chunks;
  for (int i = 0; i < 48; ++i) chunks += "10000\r\n" + std::string(0x10000, 'a') + "\r\n";
  const std::string request = "POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\n"
                              "Authorization: Bearer " + writer_ + "\r\n"
                              "Content-Type: multipart/form-data; boundary=b\r\n"
                              "Transfer-Encoding: chunked\r\n\r\n" + chunks + "0\r\n\r\n" +
                              HiddenGet(reader_);
  const std::string reply = Exchange(port_, request);
  EXPECT_EQ(reply.rfind("HTTP/1.1 411", 0), 0u) << reply.substr(0, 200);
  EXPECT_NE(reply.find("Connection: close"), std::string::npos);
  EXPECT_NE(reply.find("Transfer-Encoding (chunked) is not accepted"), std::string::npos);
  EXPECT_EQ(Responses(reply), 1) << reply;
  EXPECT_EQ(StoredRuns(), 0);
}

TEST_F(ServiceTest, CompressedBodiesAreRefused) {
  StartService();
  const std::string body(1000, 'x');  // never inflated: the header alone decides
  const std::string request = "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\n"
                              "Authorization: Bearer " + reader_ + "\r\n"
                              "Content-Type: application/json\r\nContent-Encoding: gzip\r\n"
                              "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
                              body + HiddenGet(reader_);
  const std::string reply = Exchange(port_, request);
  EXPECT_EQ(reply.rfind("HTTP/1.1 415", 0), 0u) << reply.substr(0, 200);
  EXPECT_NE(reply.find("Content-Encoding 'gzip' is not accepted"), std::string::npos);
  EXPECT_EQ(Responses(reply), 1) << reply;
}

TEST_F(ServiceTest, ARequestHiddenInTheBodyOfARefusedOneNeverRuns) {
  config_.max_upload_mb = 1;
  StartService();
  // Early refusals: no key (401), over the limit (413), unknown route (404). Each
  // body is a request of its own that must be read as body, or not at all.
  const std::string hidden = HiddenGet(reader_);
  const std::string big(2u << 20, 'a');
  for (const std::string& request :
       {"POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(hidden.size()) +
            "\r\n\r\n" + hidden,
        "POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + writer_ +
            "\r\nContent-Type: application/json\r\nContent-Length: " +
            std::to_string(big.size() + hidden.size()) + "\r\n\r\n" + hidden + big,
        "POST /nowhere HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: " +
            std::to_string(hidden.size()) + "\r\n\r\n" + hidden}) {
    const std::string reply = Exchange(port_, request);
    EXPECT_EQ(Responses(reply), 1) << reply.substr(0, 400);
    EXPECT_EQ(reply.find("\"devices\""), std::string::npos) << "the hidden request ran";
  }
  // The server still serves.
  EXPECT_EQ(Get("/v1/devices", reader_)->status, 200);
  EXPECT_EQ(Upload("SIM00001", SimulatedRunFiles(1, "SIM00001", 4))->status, 201);
}

TEST_F(ServiceTest, OverlongAndNumerousHeadersAreRefused) {
  StartService();
  // A 16 MB header line: the library answers 400 and stops reading.
  const std::string long_line = Exchange(
      port_, "GET /v1/devices HTTP/1.1\r\nHost: x\r\nX-Long: " + std::string(16u << 20, 'a') +
                 "\r\n\r\n");
  EXPECT_EQ(long_line.rfind("HTTP/1.1 400", 0), 0u) << long_line.substr(0, 100);
  // 5000 headers: refused, and the connection ends.
  std::string many = "GET /v1/devices HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 5000; ++i) many += "X-H" + std::to_string(i) + ": v\r\n";
  const std::string reply = Exchange(port_, many + "\r\n" + HiddenGet(reader_));
  EXPECT_EQ(reply.rfind("HTTP/1.1 431", 0), 0u) << reply.substr(0, 100);
  EXPECT_NE(reply.find("at most 100 are accepted"), std::string::npos);
  EXPECT_EQ(Responses(reply), 1);
  EXPECT_EQ(Get("/v1/devices", reader_)->status, 200);
}

// Opens a connection, makes one request on it and leaves it open (keep-alive).
int IdleConnection(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  if (::connect(s, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) return -1;
  const std::string request = "GET /livez HTTP/1.1\r\nHost: x\r\n\r\n";
  if (::send(s, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
    return -1;
  }
  char buf[1024];
  timeval timeout{2, 0};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  return ::recv(s, buf, sizeof buf, 0) > 0 ? s : -1;
}

TEST_F(ServiceTest, TwoHundredIdleKeepAliveConnectionsDoNotStallANewClient) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  std::vector<int> idle;
  for (int i = 0; i < 200; ++i) {
    const int s = IdleConnection(port_);
    ASSERT_GE(s, 0) << "connection " << i;
    idle.push_back(s);
  }
  // Well inside the 5 s an idle connection may hold a worker: a client stalled
  // behind the idle ones would time out (a bound, not a benchmark).
  httplib::Client c("127.0.0.1", port_);
  c.set_connection_timeout(1);
  c.set_read_timeout(1);
  httplib::Result r = c.Get("/v1/devices/SIM00001/calibration", Auth(reader_));
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  for (int s : idle) ::close(s);
}

}  // namespace
}  // namespace imucal
