// EventServer on a loopback port, driven by raw sockets: pipelined requests, heads
// in pieces, keep-alive limits, "100 Continue", and that neither idle connections
// nor a busy worker keep other clients waiting.
#include "server/event_server.h"

#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/raw_connection.h"

namespace imucal {
namespace {

using imucal::testing::RawConnection;
using namespace std::chrono_literals;

const std::string kQuick = "GET /quick HTTP/1.1\r\nHost: x\r\n\r\n";

std::string Echo(const std::string& body) {
  return "POST /echo HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\n\r\n" + body;
}

// GET /quick is answered from memory (on an event thread; ?size=N: N bytes), GET
// /held by a worker once the test releases it, POST /echo by a worker, the body
// sent back.
class EventServerTest : public ::testing::Test {
 protected:
  void Start(EventServerOptions options) {
    library_.server().Get("/held", [this](const httplib::Request&, httplib::Response& res) {
      entered_.set_value();
      released_.wait();
      res.set_content("held", "text/plain");
    });
    library_.server().Post("/echo", [](const httplib::Request& req, httplib::Response& res) {
      res.set_content(req.body, "text/plain");
    });
    EventHandlers handlers;
    handlers.from_memory = [](const RequestHead& head, std::string_view,
                              EventHandlers::Clock::time_point) -> std::optional<Reply> {
      if (head.path != "/quick") return std::nullopt;
      const std::size_t size = head.query.starts_with("size=")
                                   ? std::stoul(std::string(head.query.substr(5)))
                                   : 0;
      return Reply::Content(size == 0 ? "quick" : std::string(size, 'q'), "text/plain");
    };
    handlers.refuse = [](const Status& refusal, const RequestHead*, std::string_view,
                         EventHandlers::Clock::time_point) { return Problem(refusal); };
    server_ = std::make_unique<EventServer>(std::move(options), std::move(handlers), library_);
    Result<int> port = server_->Listen("127.0.0.1", 0);
    ASSERT_TRUE(port.ok()) << port.status().message();
    port_ = *port;
    thread_ = std::thread([this] { server_->Serve(); });
    for (int i = 0; i < 1000 && !server_->running(); ++i) std::this_thread::sleep_for(1ms);
    ASSERT_TRUE(server_->running());
  }

  void Release() {
    if (!released_once_) release_.set_value();
    released_once_ = true;
  }

  void TearDown() override {
    Release();
    if (server_) {
      server_->Stop();
      thread_.join();
    }
  }

  HttpLibrary library_{5, 1000};
  std::unique_ptr<EventServer> server_;
  int port_ = -1;
  std::thread thread_;
  std::promise<void> entered_;  // set when GET /held has begun
  std::promise<void> release_;
  std::shared_future<void> released_ = release_.get_future().share();
  bool released_once_ = false;
};

TEST_F(EventServerTest, PipelinedRequestsAreAnsweredInOrder) {
  Start({});
  RawConnection c(port_);
  ASSERT_TRUE(c.Send(kQuick + Echo("first") + kQuick + Echo("second")));
  const std::string reply = c.ReadResponses(4, 2s);
  ASSERT_EQ(RawConnection::CompleteResponses(reply), 4) << reply;
  const std::size_t first = reply.find("\r\n\r\nfirst");
  const std::size_t second = reply.find("\r\n\r\nsecond");
  EXPECT_LT(reply.find("\r\n\r\nquick"), first);
  EXPECT_LT(first, reply.rfind("\r\n\r\nquick"));
  EXPECT_LT(reply.rfind("\r\n\r\nquick"), second);
  EXPECT_NE(second, std::string::npos);
}

TEST_F(EventServerTest, AHeadSentInPiecesIsAnswered) {
  Start({});
  RawConnection c(port_);
  for (const char* piece : {"GET /qu", "ick HTTP/1.1\r\nHo", "st: x\r\n", "\r\n"}) {
    ASSERT_TRUE(c.Send(piece));
    std::this_thread::sleep_for(20ms);  // each piece arrives on its own
  }
  const std::string reply = c.ReadResponses(1, 2s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), 0u) << reply;
  EXPECT_NE(reply.find("\r\n\r\nquick"), std::string::npos) << reply;
}

TEST_F(EventServerTest, AHeadLargerThanTheReadBufferIsServed) {
  Start({});
  RawConnection c(port_);
  // 21 KB of header lines, each under the library's 8 KB line limit.
  std::string head = "GET /quick HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 3; ++i) head += "X-Big-" + std::to_string(i) + ": " + std::string(7000, 'a') + "\r\n";
  ASSERT_TRUE(c.Send(head + "\r\n"));
  const std::string reply = c.ReadResponses(1, 2s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 200", 0), 0u) << reply.substr(0, 200);
}

TEST_F(EventServerTest, IdleConnectionsAndUnfinishedHeadsAreClosedAfterTheKeepAliveTimeout) {
  Start({.keep_alive_timeout = 1s});
  RawConnection idle(port_);
  ASSERT_TRUE(idle.Send(kQuick));
  ASSERT_EQ(RawConnection::CompleteResponses(idle.ReadResponses(1, 2s)), 1);
  RawConnection unfinished(port_);
  ASSERT_TRUE(unfinished.Send("GET /quick HTTP/1.1\r\nHost: x\r\n"));  // never its empty line
  idle.ReadToClose(5s);
  EXPECT_TRUE(idle.closed());
  const std::string reply = unfinished.ReadToClose(5s);
  EXPECT_TRUE(unfinished.closed());
  EXPECT_EQ(RawConnection::Responses(reply), 0) << reply;
}

TEST_F(EventServerTest, TheLastRequestAllowedOnAConnectionIsAnsweredWithClose) {
  Start({.keep_alive_max_requests = 2});
  RawConnection c(port_);
  ASSERT_TRUE(c.Send(kQuick + kQuick + kQuick));
  const std::string reply = c.ReadToClose(2s);
  EXPECT_TRUE(c.closed());
  EXPECT_EQ(RawConnection::Responses(reply), 2) << reply;
  EXPECT_NE(reply.find("Connection: close", reply.rfind("HTTP/1.1 ")), std::string::npos) << reply;
}

TEST_F(EventServerTest, ContinueIsSentBeforeTheBodyIsRead) {
  Start({});
  RawConnection c(port_);
  ASSERT_TRUE(c.Send("POST /echo HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\n"
                     "Content-Length: 5\r\nExpect: 100-continue\r\n\r\n"));
  const std::string interim = c.Read(2s, [](const std::string& s) {
    return s.find("\r\n\r\n") != std::string::npos;
  });
  ASSERT_EQ(interim.rfind("HTTP/1.1 100 Continue", 0), 0u) << interim;
  ASSERT_TRUE(c.Send("hello"));
  const std::string reply = c.ReadResponses(2, 2s);
  EXPECT_NE(reply.find("\r\n\r\nhello"), std::string::npos) << reply;
}

TEST_F(EventServerTest, IdleConnectionsHoldNoWorker) {
  Start({.workers = 1});
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 20; ++i) {
    idle.push_back(std::make_unique<RawConnection>(port_));
    ASSERT_TRUE(idle.back()->Send(Echo("idle")));  // a worker's request; then silence
    ASSERT_EQ(RawConnection::CompleteResponses(idle.back()->ReadResponses(1, 2s)), 1) << i;
  }
  RawConnection c(port_);
  ASSERT_TRUE(c.Send(Echo("new")));
  EXPECT_NE(c.ReadResponses(1, 2s).find("\r\n\r\nnew"), std::string::npos);
}

TEST_F(EventServerTest, AQuickRequestIsAnsweredWhileTheOnlyWorkerIsBusy) {
  Start({.workers = 1});
  RawConnection held(port_);
  ASSERT_TRUE(held.Send("GET /held HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(entered_.get_future().wait_for(2s), std::future_status::ready);
  RawConnection quick(port_);
  ASSERT_TRUE(quick.Send(kQuick));
  EXPECT_NE(quick.ReadResponses(1, 2s).find("\r\n\r\nquick"), std::string::npos);
  EXPECT_EQ(RawConnection::Responses(held.ReadToClose(50ms)), 0);  // still held
  Release();
  EXPECT_NE(held.ReadResponses(1, 2s).find("\r\n\r\nheld"), std::string::npos);
}

TEST_F(EventServerTest, AClientSlowToReadHoldsNoEventThread) {
  Start({.event_threads = 1});
  RawConnection slow(port_);
  const std::string big = "GET /quick?size=4000000 HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_TRUE(slow.Send(big + big));  // 8 MB of answers, more than the sockets buffer, unread
  RawConnection other(port_);
  ASSERT_TRUE(other.Send(kQuick));
  EXPECT_NE(other.ReadResponses(1, 2s).find("\r\n\r\nquick"), std::string::npos);
  const std::string reply = slow.ReadResponses(2, 10s);
  EXPECT_EQ(RawConnection::CompleteResponses(reply), 2);
  EXPECT_GT(reply.size(), 8000000u);
}

TEST_F(EventServerTest, ABodyTrickledBelowTheMinimumRateEndsItsConnection) {
  Start({.min_request_bytes_per_s = 1000, .min_rate_grace = 1s});
  RawConnection slow(port_);
  ASSERT_TRUE(slow.Send("POST /echo HTTP/1.1\r\nHost: x\r\nContent-Type: text/plain\r\n"
                        "Content-Length: 100000\r\n\r\n"));
  // 100 bytes a second, for up to 5 s: well under the minimum.
  for (int i = 0; i < 50 && slow.Send(std::string(10, 'a')); ++i) {
    slow.ReadToClose(100ms);
    if (slow.closed()) break;
  }
  EXPECT_TRUE(slow.closed());
  // One sent at full speed meanwhile is served.
  RawConnection fast(port_);
  ASSERT_TRUE(fast.Send(Echo(std::string(100000, 'b'))));
  EXPECT_EQ(RawConnection::CompleteResponses(fast.ReadResponses(1, 2s)), 1);
}

TEST_F(EventServerTest, AConnectionPastTheLimitIsAnswered503AndASlotFreesWhenOneCloses) {
  Start({.max_connections = 3});
  std::vector<std::unique_ptr<RawConnection>> open;
  for (int i = 0; i < 3; ++i) {
    open.push_back(std::make_unique<RawConnection>(port_));
    // Half a head: the connection holds its slot and a buffer, and no answer comes.
    ASSERT_TRUE(open.back()->Send("GET /quick HTTP/1.1\r\nHost: x\r\nX-Pad: " +
                                  std::string(30000, 'p')));
  }
  for (int i = 0; i < 1000 && server_->OpenConnections() < 3; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_EQ(server_->OpenConnections(), 3u);
  RawConnection past(port_);
  ASSERT_TRUE(past.Send(kQuick));
  const std::string refused = past.ReadToClose(2s);
  EXPECT_TRUE(past.closed());
  EXPECT_EQ(refused.rfind("HTTP/1.1 503", 0), 0u) << refused;
  EXPECT_NE(refused.find("Retry-After: 1\r\n"), std::string::npos) << refused;
  EXPECT_NE(refused.find("3 connections open, its limit"), std::string::npos) << refused;
  EXPECT_EQ(server_->OpenConnections(), 3u);  // the refused one took no slot
  open.pop_back();  // the client goes: its slot is free again
  for (int i = 0; i < 1000 && server_->OpenConnections() > 2; ++i) std::this_thread::sleep_for(1ms);
  RawConnection next(port_);
  ASSERT_TRUE(next.Send(kQuick));
  EXPECT_NE(next.ReadResponses(1, 2s).find("\r\n\r\nquick"), std::string::npos);
}

TEST_F(EventServerTest, StopAnswersTheRequestInFlightAndClosesIdleConnections) {
  Start({});
  RawConnection idle(port_);
  ASSERT_TRUE(idle.Send(kQuick));
  ASSERT_EQ(RawConnection::CompleteResponses(idle.ReadResponses(1, 2s)), 1);
  RawConnection held(port_);
  ASSERT_TRUE(held.Send("GET /held HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_EQ(entered_.get_future().wait_for(2s), std::future_status::ready);
  server_->Stop();
  Release();
  const std::string reply = held.ReadResponses(1, 2s);
  EXPECT_NE(reply.find("\r\n\r\nheld"), std::string::npos) << reply;
  thread_.join();
  server_.reset();
  idle.ReadToClose(2s);
  EXPECT_TRUE(idle.closed());
}

}  // namespace
}  // namespace imucal
