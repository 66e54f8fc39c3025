// Wiring of the service.
#include "server/service.h"

#include <map>
#include <string>

#include "http/log.h"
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

void StderrLine(const std::string& line) {
  if (t_batching_log) {
    t_log_lines += line;
    t_log_lines += '\n';
  } else {
    StderrWriter::Get().Append(line + '\n');
  }
}

constexpr std::chrono::seconds kKeepAliveTimeout{5};
constexpr std::size_t kKeepAliveMaxRequests = 1000;

}  // namespace

Service::Service(Store& store, const ServiceConfig& config)
    : config_(config),
      store_(store),
      api_(store_, ApiOptions{.anonymous_read = config_.anonymous_read,
                              .max_upload_bytes = config_.max_upload_mb << 20,
                              .openapi_json = std::string(kOpenApi.front().content),
                              .web_files = WebFiles(),
                              .access_log = config_.access_log ? config_.access_log : StderrLine,
                              .server_gauges =
                                  [this] {
                                    return ServerGauges{server_.OpenConnections(),
                                                        server_.WaitingForWorker(),
                                                        StderrWriter::Get().Dropped()};
                                  },
                              .request_timed_out = &EventServer::RequestTimedOut,
                              .stopping = [this] { return server_.Stopping(); },
                              .cors_origins = config_.cors_origins}),
      library_(static_cast<int>(kKeepAliveTimeout.count()), kKeepAliveMaxRequests),
      server_(EventServerOptions{.workers = config_.threads,
                                 .keep_alive_timeout = kKeepAliveTimeout,
                                 .keep_alive_max_requests = kKeepAliveMaxRequests,
                                 .read_timeout = config_.body_timeout,
                                 .min_rate_grace = config_.body_timeout,
                                 .max_body_bytes = config_.max_upload_mb << 20,
                                 .max_connections = config_.max_connections},
              EventHandlers{.from_memory =
                                [this](const RequestHead& head, std::string_view remote,
                                       EventHandlers::Clock::time_point received) {
                                  return api_.AnswerFromMemory(head, remote, received);
                                },
                            .refuse =
                                [this](const Status& refusal, const RequestHead* head,
                                       std::string_view remote,
                                       EventHandlers::Clock::time_point received) {
                                  return api_.Refusal(refusal, head, remote, received);
                                },
                            .begin_batch = [this] { BeginBatch(); },
                            .end_batch = [this] { EndBatch(); }},
              library_) {
  api_.Install(library_.server());
}

Service::~Service() { Stop(); }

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

Result<int> Service::Bind() { return server_.Listen(config_.host, config_.port); }

void Service::Run() { server_.Serve(); }

void Service::Stop() { server_.Stop(); }

}  // namespace imucal
