// imucald: the imucal calibration service, and its key management.
#include <malloc.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "domain/rfc3339.h"
#include "http/keys.h"
#include "http/log.h"
#include "http/problem.h"
#include "server/config.h"
#include "server/open_store.h"
#include "server/service.h"
#include "server/stderr_writer.h"
#include "server/store_copy.h"

namespace imucal {
namespace {

constexpr const char* kUsage =
    "usage: imucald serve [--db DB] [--db-pool N] [--listen HOST:PORT] [--anonymous-read]\n"
    "                     [--cors-origins ORIGIN[,ORIGIN...]] [--max-connections N]\n"
    "                     [--max-upload-mb N] [--threads N]\n"
    "       imucald keys add --db DB --scope read|write|admin [--name NAME]\n"
    "       imucald keys list --db DB\n"
    "       imucald keys revoke --db DB KEY_ID\n"
    "       imucald backup --db FILE OUT   (a consistent copy, while the server runs)\n"
    "       imucald copy-store --from DB --to DB   (everything, into an empty store; verified)\n"
    "       imucald healthcheck [--listen HOST:PORT]   (exit 0 when /readyz answers 200)\n"
    "DB is an SQLite file path or a postgresql:// URI.\n"
    "serve flags may also be set as IMUCAL_DB, IMUCAL_DB_POOL, IMUCAL_LISTEN,\n"
    "IMUCAL_ANONYMOUS_READ, IMUCAL_CORS_ORIGINS, IMUCAL_MAX_CONNECTIONS, IMUCAL_MAX_UPLOAD_MB,\n"
    "IMUCAL_THREADS.\n"
    "Defaults: --db imucal.db --db-pool 8 --listen 127.0.0.1:8080 --max-connections 1024\n"
    "--max-upload-mb 64 --threads 64; no CORS origin (browsers on other origins are refused)";

int Fail(const std::string& message, int code = 1) {
  std::cerr << "imucald: " << message << "\n";
  return code;
}

// The soft limit on open files raised to the hard one: each client connection is one.
void RaiseOpenFileLimit() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
  }
}

int Serve(const std::vector<std::string>& args) {
  // Each of the many HTTP workers would otherwise get a malloc arena of its own,
  // which keeps the memory of the uploads it served. Upload bodies (megabytes) are
  // mapped and unmapped whole: glibc's default threshold grows after the first
  // large free, after which such buffers stay in the arenas.
  mallopt(M_ARENA_MAX, 2);
  mallopt(M_MMAP_THRESHOLD, 256 << 10);
  // A log reader that goes away must not end the service: writes to its pipe then
  // fail with EPIPE, and the lines are dropped (sockets are written with MSG_NOSIGNAL).
  ::signal(SIGPIPE, SIG_IGN);
  // Every line serve writes is a JSON object, written by a thread of its own.
  SetLogSink([](std::string_view line) { StderrWriter::Get().Append(line); });
  const auto failed = [](const Status& s, int code) {
    Log(LogLevel::kError, "imucald did not start", {{"cause", s.message()}});
    return code;
  };
  Result<ServeConfig> config = ParseServeConfig(args, [](const char* v) { return std::getenv(v); });
  if (!config.ok()) return failed(config.status(), 2);
  RaiseOpenFileLimit();
  // SIGTERM and SIGINT are taken by one thread with sigwait, which stops the
  // server cleanly: the listener closes and in-flight requests finish.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Result<std::unique_ptr<Store>> store =
      OpenStore(config->db, {.connections = config->db_pool});
  if (!store.ok()) return failed(store.status(), 1);
  Service service(**store, config->service);
  Result<int> port = service.Bind();
  if (!port.ok()) return failed(port.status(), 1);
  std::thread stopper([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    Log(LogLevel::kInfo, "stopping", {{"signal", signal}});
    service.Stop();
  });
  Log(LogLevel::kInfo, "serving",
      {{"db", DescribeStore(config->db)},
       {"address", "http://" + config->service.host + ":" + std::to_string(*port)}});
  service.Run();
  // Run returns after Stop; a Run that ended by itself needs the stopper woken.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  Log(LogLevel::kInfo, "stopped");
  return 0;
}

// The store of --db, for the commands that work on it (keys, backup).
Result<std::unique_ptr<Store>> OpenDb(const ParsedFlags& flags) {
  auto db = flags.values.find("db");
  if (db == flags.values.end()) return Status::InvalidInput("--db is required (a file or a postgresql:// URI)");
  return OpenStore(db->second, {.connections = 1});
}

int Keys(const std::vector<std::string>& args) {
  if (args.empty()) return Fail(std::string("keys needs add, list or revoke\n") + kUsage, 2);
  const std::string verb = args[0];
  Result<ParsedFlags> flags =
      ParseFlags({args.begin() + 1, args.end()}, {"db", "scope", "name"}, {});
  if (!flags.ok()) return Fail(flags.status().message() + "\n" + kUsage, 2);
  if (verb == "add") {
    auto scope_flag = flags->values.find("scope");
    if (scope_flag == flags->values.end()) return Fail("keys add needs --scope read|write|admin", 2);
    Result<Scope> scope = ParseScope(scope_flag->second);
    if (!scope.ok()) return Fail(scope.status().message(), 2);
    Result<std::unique_ptr<Store>> store = OpenDb(*flags);
    if (!store.ok()) return Fail(store.status().message());
    const std::string name = flags->values.count("name") ? flags->values["name"] : "";
    Result<GeneratedKey> key = GenerateKey(*scope, name, NowUnixSeconds());
    if (!key.ok()) return Fail(key.status().message());
    if (Status s = (*store)->AddKey(key->record); !s.ok()) return Fail(s.message());
    std::cout << key->token << "\n";
    std::cerr << "imucald: key " << key->record.key_id << " (scope " << Name(*scope)
              << ") stored; the line above is its only copy\n";
    return 0;
  }
  if (verb == "list") {
    Result<std::unique_ptr<Store>> store = OpenDb(*flags);
    if (!store.ok()) return Fail(store.status().message());
    Result<std::vector<ApiKey>> keys = (*store)->ListKeys();
    if (!keys.ok()) return Fail(keys.status().message());
    std::cout << "key_id        scope  created               revoked               name\n";
    for (const ApiKey& k : *keys) {
      std::printf("%-12s  %-5s  %s  %-20s  %s\n", k.key_id.c_str(),
                  std::string(Name(k.scope)).c_str(), FormatRfc3339(k.created_at_unix_s).c_str(),
                  k.revoked_at_unix_s ? FormatRfc3339(*k.revoked_at_unix_s).c_str() : "-",
                  k.name.c_str());
    }
    return 0;
  }
  if (verb == "revoke") {
    if (flags->positional.size() != 1) return Fail("keys revoke needs one KEY_ID", 2);
    Result<std::unique_ptr<Store>> store = OpenDb(*flags);
    if (!store.ok()) return Fail(store.status().message());
    if (Status s = (*store)->RevokeKey(flags->positional[0], NowUnixSeconds()); !s.ok()) {
      return Fail(s.message());
    }
    std::cerr << "imucald: key " << flags->positional[0] << " revoked\n";
    return 0;
  }
  return Fail("unknown keys command '" + verb + "'\n" + kUsage, 2);
}

int Backup(const std::vector<std::string>& args) {
  Result<ParsedFlags> flags = ParseFlags(args, {"db"}, {});
  if (!flags.ok()) return Fail(flags.status().message() + "\n" + kUsage, 2);
  if (flags->positional.size() != 1) return Fail("backup needs --db PATH and one OUT file", 2);
  Result<std::unique_ptr<Store>> store = OpenDb(*flags);
  if (!store.ok()) return Fail(store.status().message());
  if (Status s = (*store)->Backup(flags->positional[0]); !s.ok()) return Fail(s.message());
  std::cerr << "imucald: backed up to " << flags->positional[0] << "\n";
  return 0;
}

int CopyStoreCommand(const std::vector<std::string>& args) {
  Result<ParsedFlags> flags = ParseFlags(args, {"from", "to"}, {});
  if (!flags.ok()) return Fail(flags.status().message() + "\n" + kUsage, 2);
  if (!flags->values.count("from") || !flags->values.count("to") || !flags->positional.empty()) {
    return Fail("copy-store needs --from DB and --to DB", 2);
  }
  const auto progress = [](const std::string& line) { std::cerr << "imucald: " << line << "\n"; };
  if (Status s = CopyStore(flags->values["from"], flags->values["to"], progress); !s.ok()) {
    return Fail("copy-store: " + s.message());
  }
  std::cerr << "imucald: copied " << DescribeStore(flags->values["from"]) << " to "
            << DescribeStore(flags->values["to"]) << "\n";
  return 0;
}

// For a container's HEALTHCHECK, which has no curl: asks /readyz of the server
// that --listen (or IMUCAL_LISTEN) names, on loopback when it listens on all
// addresses.
int Healthcheck(const std::vector<std::string>& args) {
  Result<ServeConfig> serve = ParseServeConfig(args, [](const char* v) { return std::getenv(v); });
  if (!serve.ok()) return Fail(serve.status().message(), 2);
  const ServiceConfig& config = serve->service;
  const std::string host = config.host == "0.0.0.0" ? "127.0.0.1"
                           : config.host == "::"    ? "::1"
                                                    : config.host;
  httplib::Client client(host, config.port);
  client.set_connection_timeout(2);
  client.set_read_timeout(2);
  const httplib::Result r = client.Get("/readyz");
  if (!r) return Fail("healthcheck: no answer from " + host + ":" + std::to_string(config.port));
  if (r->status != kHttpOk) return Fail("healthcheck: /readyz answered " + std::to_string(r->status));
  return 0;
}

}  // namespace
}  // namespace imucal

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return imucal::Fail(imucal::kUsage, 2);
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "serve") return imucal::Serve(rest);
  if (args[0] == "keys") return imucal::Keys(rest);
  if (args[0] == "backup") return imucal::Backup(rest);
  if (args[0] == "copy-store") return imucal::CopyStoreCommand(rest);
  if (args[0] == "healthcheck") return imucal::Healthcheck(rest);
  if (args[0] == "--help" || args[0] == "help") {
    std::cout << imucal::kUsage << "\n";
    return 0;
  }
  return imucal::Fail("unknown command '" + args[0] + "'\n" + imucal::kUsage, 2);
}
