// Defences against cpp-httplib 0.11.4's flaws (notes/cpp-httplib-0.11.md), each
// shown on the wire with a raw socket: chunked and compressed bodies are refused
// with bounded memory, and no request hidden in a body is ever executed.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/raw_connection.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::Exchange;
using imucal::testing::RawConnection;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

int Responses(const std::string& reply) { return RawConnection::Responses(reply); }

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
  // A 16 MB header line: refused once it passes 8 KB, and the rest is never read
  // as a request.
  const std::string long_line = Exchange(
      port_, "GET /v1/devices HTTP/1.1\r\nHost: x\r\nX-Long: " + std::string(16u << 20, 'a') +
                 "\r\n\r\n" + HiddenGet(reader_));
  EXPECT_EQ(long_line.rfind("HTTP/1.1 431", 0), 0u) << long_line.substr(0, 100);
  EXPECT_NE(long_line.find("header line 2 is longer than 8192 bytes"), std::string::npos);
  EXPECT_EQ(Responses(long_line), 1);
  // 5000 headers: refused, and the connection ends.
  std::string many = "GET /v1/devices HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 5000; ++i) many += "X-H" + std::to_string(i) + ": v\r\n";
  const std::string reply = Exchange(port_, many + "\r\n" + HiddenGet(reader_));
  EXPECT_EQ(reply.rfind("HTTP/1.1 431", 0), 0u) << reply.substr(0, 100);
  EXPECT_NE(reply.find("more than 100 header fields"), std::string::npos);
  EXPECT_EQ(Responses(reply), 1);
  EXPECT_EQ(Get("/v1/devices", reader_)->status, 200);
}

// Opens a connection, makes one request on it and leaves it open (keep-alive).
std::unique_ptr<RawConnection> IdleConnection(int port) {
  auto c = std::make_unique<RawConnection>(port);
  if (!c->Send("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n") ||
      RawConnection::CompleteResponses(c->ReadResponses(1, std::chrono::seconds(2))) != 1) {
    return nullptr;
  }
  return c;
}

TEST_F(ServiceTest, TwoHundredIdleKeepAliveConnectionsDoNotStallANewClient) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 200; ++i) {
    idle.push_back(IdleConnection(port_));
    ASSERT_NE(idle.back(), nullptr) << "connection " << i;
  }
  // A client stalled behind the idle ones (cpp-httplib's own loop gives each open
  // connection a worker, for up to 5 s idle) would time out (a bound, not a benchmark).
  httplib::Client c("127.0.0.1", port_);
  c.set_connection_timeout(1);
  c.set_read_timeout(1);
  httplib::Result r = c.Get("/v1/devices/SIM00001/calibration", Auth(reader_));
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
}

}  // namespace
}  // namespace imucal
