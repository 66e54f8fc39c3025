// Wiring of the service.
#include "server/service.h"

#include <algorithm>
#include <cstdio>
#include <mutex>

#include "server/embedded.h"

namespace imucal {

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
                               std::string(kOpenApi.front().content), {}, config_.access_log}) {
  const int threads = config_.threads;
  server_.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server_.set_tcp_nodelay(true);  // no Nagle delay on small responses
  // The library's default closes a keep-alive connection after 5 requests.
  server_.set_keep_alive_max_count(1000);
  server_.set_read_timeout(10);
  server_.set_write_timeout(10);
  api_.Install(&server_);
}

Service::~Service() { Stop(); }

void ServiceConfig::StderrLine(const std::string& line) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
}

Result<int> Service::Bind() {
  if (config_.port == 0) {
    const int port = server_.bind_to_any_port(config_.host);
    if (port < 0) return Status::Internal("cannot listen on " + config_.host);
    return port;
  }
  if (!server_.bind_to_port(config_.host, config_.port)) {
    return Status::Internal("cannot listen on " + config_.host + ":" +
                            std::to_string(config_.port) + " (in use, or not an address here)");
  }
  return config_.port;
}

void Service::Run() { server_.listen_after_bind(); }

void Service::Stop() { server_.stop(); }

}  // namespace imucal
