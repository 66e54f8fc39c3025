// imucald's service: the SQLite store, the HTTP API and the HTTP server, wired
// together and configured. Used by main and by the integration tests.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "api/http_api.h"
#include "server/event_server.h"
#include "server/sqlite_store.h"

namespace imucal {

struct ServiceConfig {
  std::string db_path = "imucal.db";  // --db, IMUCAL_DB
  std::string host = "127.0.0.1";     // --listen HOST:PORT, IMUCAL_LISTEN
  int port = 8080;                    // 0: any free port
  bool anonymous_read = false;        // --anonymous-read, IMUCAL_ANONYMOUS_READ
  std::size_t max_upload_mb = 64;     // --max-upload-mb, IMUCAL_MAX_UPLOAD_MB
  // --threads, IMUCAL_THREADS: HTTP workers, the requests processed at once. Open
  // connections wait for their next request without holding one (EventServer).
  int threads = 64;
  // One JSON line per request; to stderr unless replaced (by StderrWriter's
  // thread, the lines of a batch of quick requests together), none when empty.
  std::function<void(const std::string& line)> access_log = StderrLine;

  static void StderrLine(const std::string& line);
};

class Service {
 public:
  // Opens the database (applying migrations) and sets up the routes.
  static Result<std::unique_ptr<Service>> Create(const ServiceConfig& config);
  ~Service();

  // Binds the listening socket; returns the port (the chosen one when port is 0).
  Result<int> Bind();
  // Serves until Stop(); in-flight requests finish first.
  void Run();
  void Stop();
  bool running() const { return server_.is_running(); }

  SqliteStore& store() { return *store_; }

 private:
  Service(ServiceConfig config, std::unique_ptr<SqliteStore> store);
  // Around a batch of quick requests on an event thread (EventServerOptions).
  void BeginBatch();
  void EndBatch();

  ServiceConfig config_;
  std::unique_ptr<SqliteStore> store_;
  HttpApi api_;
  EventServer server_;
  int listen_socket_ = -1;  // the server's listening socket, once created
};

}  // namespace imucal
