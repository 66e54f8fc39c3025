// imucal-upload (run as `imucal upload`): sends a run's recordings to an imucald
// service. A program of its own so that the offline imucal carries no HTTP or TLS
// libraries, whose loading would triple its start-up time.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <thread>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "core/sensor_series.h"
#include "domain/run_kind.h"
#include "http/http.h"

namespace imucal::cli {
namespace {

constexpr const char* kUploadUsage =
    "usage: imucal upload --server URL [--key KEY] [--device SERIAL] [--kind KIND]\n"
    "                     [--manifest FILE] [--FIELD VALUE ...] [--retries N] [--json] FILE...\n"
    "KIND: six_position (default), allan, rate_table, multi_position, thermal. Each\n"
    "--FIELD is one of the kind's fields, as 'imucal run KIND --help' lists them; the\n"
    "server checks them. The key may come from IMUCAL_KEY instead (keeps it out\n"
    "of the process list); the device defaults to the files' DeviceId header; a\n"
    "rate-table run's --manifest (JSON [{file, axis, rate_deg_s}], as imucal simulate\n"
    "writes) names its recordings, found beside it when no FILE is given. An upload the\n"
    "server could not take now (503, 502, 504, no answer) is sent again, up to --retries\n"
    "times (default 4), after its Retry-After or 1, 2, 4.. s: the server stores one run\n"
    "per content, so a repeat never stores twice";

// Every field of every kind (the tables of domain/kinds/), as its flag's name and the
// field it becomes; the manifest is a file here (--manifest FILE), sent as text.
std::vector<std::pair<std::string, std::string>> FieldFlags() {
  std::vector<std::pair<std::string, std::string>> flags;
  const auto add = [&](const FieldSpec& f) {
    const std::string field(f.name);
    const bool known = std::any_of(flags.begin(), flags.end(),
                                   [&](const auto& flag) { return flag.second == field; });
    if (!known && field != "manifest") flags.emplace_back(FlagOf(field).substr(2), field);
  };
  for (const FieldSpec& f : CommonFields()) add(f);
  for (const RunKind* kind : RunKinds()) {
    for (const FieldSpec& f : kind->fields()) add(f);
  }
  return flags;
}

// What a failed exchange means to someone at the keyboard.
std::string Unreachable(const std::string& server, httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection:
      return "cannot connect to " + server + ": nothing answers there (is imucald running, on "
             "that address and port?)";
    case httplib::Error::ConnectionTimeout:
      return "cannot connect to " + server + ": no answer within 10 s (a firewall, or the "
             "wrong host?)";
    case httplib::Error::Read:
      return server + " closed the connection before answering (imucald stopped, or the upload "
             "took longer than 120 s)";
    case httplib::Error::Write:
      return server + " closed the connection while the recordings were being sent (imucald "
             "stopped, or the body is far over its --max-upload-mb)";
    default: break;
  }
  return "cannot reach " + server + ": " + httplib::to_string(error);
}

// The server's answer to a request it refused: its problem's detail, or the body
// as it came.
std::string Refusal(const httplib::Response& r) {
  const nlohmann::json problem = nlohmann::json::parse(r.body, nullptr, false);
  const std::string text = "the server answered " + std::to_string(r.status);
  if (problem.is_object() && problem.contains("detail") && problem["detail"].is_string()) {
    return text + ": " + problem["detail"].get<std::string>();
  }
  constexpr std::size_t kShown = 2000;
  return text + (r.body.empty() ? std::string(" with no body")
                                : ": " + r.body.substr(0, kShown) +
                                      (r.body.size() > kShown ? "..." : ""));
}

std::string BaseName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

int Upload(int argc, char** argv) {
  const std::vector<std::pair<std::string, std::string>> field_flags = FieldFlags();
  std::vector<FlagSpec> flags = {{"server", true}, {"key", true}, {"device", true},
                                 {"manifest", true}, {"retries", true}, {"json", false},
                                 {"help", false}};
  for (const auto& [flag, field] : field_flags) flags.push_back({flag, true});
  Result<Args> args = Args::Parse(argc, argv, 0, flags);
  if (!args.ok()) return Fail("upload", args.status().message() + "\n" + kUploadUsage, 2);
  if (args->Has("help")) {
    std::cout << kUploadUsage << "\n";
    return 0;
  }
  const std::optional<std::string> server = args->Get("server");
  std::vector<std::string> paths = args->positional();
  // The manifest is sent with the files' base names, as the server knows them.
  std::optional<std::string> manifest;
  if (const auto manifest_path = args->Get("manifest")) {
    Result<std::string> text = ReadFile(*manifest_path);
    if (!text.ok()) return Fail("upload", text.status().message());
    nlohmann::json entries = nlohmann::json::parse(*text, nullptr, false);
    if (!entries.is_array()) {
      return Fail("upload", *manifest_path + ": not a JSON array of {file, axis, rate_deg_s}");
    }
    const std::string dir = manifest_path->substr(0, manifest_path->size() -
                                                         BaseName(*manifest_path).size());
    const bool listed = paths.empty();
    for (nlohmann::json& e : entries) {
      if (!e.is_object() || !e.contains("file") || !e["file"].is_string()) {
        return Fail("upload", *manifest_path + ": every entry needs a \"file\"");
      }
      if (listed) paths.push_back(dir + e["file"].get<std::string>());
      e["file"] = BaseName(e["file"].get<std::string>());
    }
    manifest = entries.dump();
  }
  if (!server || paths.empty()) {
    return Fail("upload", std::string("needs --server and the recordings\n") + kUploadUsage, 2);
  }
  if (server->rfind("http://", 0) != 0 && server->rfind("https://", 0) != 0) {
    return Fail("upload", "--server must be a URL such as http://127.0.0.1:8080", 2);
  }
  const std::string retries_text = args->Get("retries").value_or("4");
  const int retries = std::atoi(retries_text.c_str());
  if (retries < 0 || retries > 100 || retries_text.find_first_not_of("0123456789") != std::string::npos) {
    return Fail("upload", "--retries must be a whole number from 0 to 100", 2);
  }
  std::string key = args->Get("key").value_or("");
  if (key.empty() && std::getenv("IMUCAL_KEY")) key = std::getenv("IMUCAL_KEY");
  if (key.empty()) return Fail("upload", "needs a write key: --key or IMUCAL_KEY", 2);

  httplib::MultipartFormDataItems items;
  for (const std::string& path : paths) {
    Result<std::string> content = ReadFile(path);
    if (!content.ok()) return Fail("upload", content.status().message());
    items.push_back({"recording", std::move(content.value()), BaseName(path), "text/plain"});
  }
  std::string device = args->Get("device").value_or("");
  if (device.empty()) {
    // Xsens exports and 't x y z' files alike (multi-position runs).
    Result<TriaxialSeries> first = ReadSensorText(items[0].content, paths[0], Sensor::kAccelerometer, 1);
    if (!first.ok()) return Fail("upload", first.status().message());
    if (first->device_id.empty()) {
      return Fail("upload", "no --device, and " + paths[0] +
                                " has no DeviceId header to take it from", 2);
    }
    device = first->device_id;
  }
  for (const auto& [flag, field] : field_flags) {
    if (auto v = args->Get(flag)) items.push_back({field, *v, "", ""});
  }
  if (manifest) items.push_back({"manifest", *manifest, "", ""});

  httplib::Client client(*server);
  client.set_connection_timeout(10);
  client.set_read_timeout(120);
  client.set_write_timeout(120);
  const auto send = [&] {
    return client.Post(("/v1/devices/" + device + "/runs").c_str(),
                       {{"Authorization", "Bearer " + key}}, items);
  };
  const auto transient = [](const httplib::Result& r) {
    return !r || r->status == 502 || r->status == 503 || r->status == 504;
  };
  httplib::Result r = send();
  for (int attempt = 0; transient(r) && attempt < retries; ++attempt) {
    int wait_s = 1 << std::min(attempt, 5);
    if (r && r->has_header("Retry-After")) {
      wait_s = std::clamp(std::atoi(r->get_header_value("Retry-After").c_str()), 1, 60);
    }
    std::cerr << "imucal upload: "
              << (r ? "the server answered " + std::to_string(r->status) : Unreachable(*server, r.error()))
              << "; again in " << wait_s << " s\n";
    std::this_thread::sleep_for(std::chrono::seconds(wait_s));
    r = send();
  }
  if (!r) return Fail("upload", Unreachable(*server, r.error()));
  if (r->status != 200 && r->status != 201) return Fail("upload", Refusal(*r));
  const nlohmann::json body = nlohmann::json::parse(r->body, nullptr, false);
  if (!body.is_object()) {
    return Fail("upload", "the server's answer is not a JSON object: " + r->body.substr(0, 200));
  }
  // What the server computed the run with but would rather have been told.
  if (const auto w = body.find("warnings"); w != body.end() && w->is_array()) {
    for (const nlohmann::json& warning : *w) {
      if (warning.is_string()) {
        std::cerr << "imucal upload: warning: " << warning.get<std::string>() << "\n";
      }
    }
  }
  if (args->Has("json")) {
    std::cout << body.dump(2) << "\n";
  } else {
    std::cout << (r->status == 201 ? "stored" : "already stored") << " run "
              << body.value("run_id", "?") << " of device " << device << ": " << *server
              << "/v1/devices/" << device << "/runs/" << body.value("run_id", "?") << "\n";
  }
  return 0;
}

}  // namespace imucal::cli

int main(int argc, char** argv) {
  // A server that closes while the body is being sent is an error to report (with
  // its answer, where one came), not a signal that ends the process unheard.
  std::signal(SIGPIPE, SIG_IGN);
  return imucal::cli::Upload(argc - 1, argv + 1);
}
