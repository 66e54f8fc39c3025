// imucald's service: the HTTP API over a store, served by the event server
// through cpp-httplib, wired together and configured. Used by main and by the
// integration tests.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "http/http_api.h"
#include "server/event_server.h"
#include "server/http_library.h"

namespace imucal {

struct ServiceConfig {
  std::string host = "127.0.0.1";  // --listen HOST:PORT, IMUCAL_LISTEN
  int port = 8080;                 // 0: any free port
  bool anonymous_read = false;     // --anonymous-read, IMUCAL_ANONYMOUS_READ
  std::size_t max_upload_mb = 64;  // --max-upload-mb, IMUCAL_MAX_UPLOAD_MB
  // --threads, IMUCAL_THREADS: HTTP workers, the requests processed at once. Open
  // connections wait for their next request without holding one (EventServer).
  int threads = 64;
  // --max-connections, IMUCAL_MAX_CONNECTIONS: connections open at once; one more
  // is answered 503 (EventServerOptions::max_connections).
  std::size_t max_connections = 1024;
  // How long a worker waits for more of a request's body, and after how long it
  // must have arrived at 1 KB/s at least.
  std::chrono::seconds body_timeout{10};
  // --cors-origins, IMUCAL_CORS_ORIGINS: the origins whose browsers may call the
  // API (ApiOptions::cors_origins); none by default.
  std::vector<std::string> cors_origins;
  // One JSON line per request, without its newline; to stderr (by StderrWriter's
  // thread, a batch's lines together) when empty.
  std::function<void(const std::string& line)> access_log;
};

class Service {
 public:
  // Over `store`, which must outlive the service.
  Service(Store& store, const ServiceConfig& config);
  ~Service();

  // Binds the listening socket; returns the port (the chosen one when port is 0).
  // kUnavailable when the address is in use.
  Result<int> Bind();
  // Serves until Stop(); in-flight requests finish first.
  void Run();
  void Stop();
  bool running() const { return server_.running(); }

  Store& store() { return store_; }

 private:
  // Around a batch of requests answered from memory on an event thread.
  void BeginBatch();
  void EndBatch();

  const ServiceConfig config_;
  Store& store_;
  HttpApi api_;
  HttpLibrary library_;
  EventServer server_;
};

}  // namespace imucal
