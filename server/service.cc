// Wiring of the service.
#include "server/service.h"

#include <sys/socket.h>

#include <algorithm>
#include <map>
#include <string>

#include "server/embedded.h"
#include "server/stderr_writer.h"

namespace imucal {
namespace {

// While an event thread answers a batch, its access-log lines gather here and
// are queued together at the batch's end.
thread_local bool t_batching_log = false;
thread_local std::string t_log_lines;

std::map<std::string, std::string> WebFiles() {
  std::map<std::string, std::string> files;
  for (const EmbeddedFile& f : kWeb) files.emplace(f.name, f.content);
  return files;
}

}  // namespace

Result<std::unique_ptr<Service>> Service::Create(const ServiceConfig& config) {
  Result<std::unique_ptr<SqliteStore>> store =
      SqliteStore::Open({config.db_path, std::clamp(config.threads, 2, 8), 5000});
  if (!store.ok()) return store.status();
  return std::unique_ptr<Service>(new Service(config, std::move(store.value())));
}

Service::Service(ServiceConfig config, std::unique_ptr<SqliteStore> store)
    : config_(std::move(config)),
      store_(std::move(store)),
      api_(*store_, ApiOptions{config_.anonymous_read, config_.max_upload_mb << 20, 100,
                               std::string(kOpenApi.front().content), WebFiles(), {},
                               config_.access_log,
                               [this] {
                                 return ServerGauges{server_.OpenConnections(),
                                                     server_.WaitingForWorker()};
                               }}),
      server_(EventServerOptions{.workers = config_.threads,
                                 .quick = &HttpApi::IsQuick,
                                 .begin_batch = [this] { BeginBatch(); },
                                 .end_batch = [this] { EndBatch(); }}) {
  // 0.11.4 listens with a backlog of 5: 32 clients connecting at once overflow it,
  // and the dropped handshakes cost their requests 200 ms to 1 s of retransmission.
  // The socket is kept here so that Bind can listen again with a full backlog.
  server_.set_socket_options([this](socket_t sock) {
    httplib::default_socket_options(sock);
    listen_socket_ = sock;
  });
  api_.Install(&server_);
}

Service::~Service() { Stop(); }

void ServiceConfig::StderrLine(const std::string& line) {
  if (t_batching_log) {
    t_log_lines += line;
    t_log_lines += '\n';
  } else {
    StderrWriter::Get().Append(line + '\n');
  }
}

void Service::BeginBatch() {
  api_.BeginBatch();
  t_batching_log = true;
}

void Service::EndBatch() {
  api_.EndBatch();
  t_batching_log = false;
  if (!t_log_lines.empty()) StderrWriter::Get().Append(t_log_lines);
  t_log_lines.clear();
}

Result<int> Service::Bind() {
  int port = config_.port;
  if (port == 0) {
    port = server_.bind_to_any_port(config_.host);
    if (port < 0) return Status::Internal("cannot listen on " + config_.host);
  } else if (!server_.bind_to_port(config_.host, port)) {
    return Status::Internal("cannot listen on " + config_.host + ":" + std::to_string(port) +
                            " (in use, or not an address here)");
  }
  if (::listen(listen_socket_, SOMAXCONN) != 0) {
    return Status::Internal("cannot set the listen backlog on " + config_.host);
  }
  return port;
}

void Service::Run() { server_.Serve(); }

void Service::Stop() { server_.stop(); }

}  // namespace imucal
