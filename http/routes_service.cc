// The service's own routes: liveness, readiness, metrics, the OpenAPI document and
// the dashboard's files.
#include <cstring>

#include "core/messages.h"
#include "http/log.h"
#include "http/process_metrics.h"
#include "http/routes.h"

namespace imucal::routes {
namespace {

// How long a readiness check is answered from memory.
constexpr std::chrono::seconds kReadinessFresh{1};

Reply ReadinessReply(const Status& status) {
  if (status.ok()) return Reply::Json({{"status", "ready"}});
  Reply reply = Problem(Status::Unavailable("not ready: the database cannot be used now (the "
                                            "server's log has why)"));
  reply.cause.clear();  // logged once, when it changes (Readyz), not at every probe
  return reply;
}

}  // namespace

Reply Livez(ApiContext&, const Call&) { return Reply::Json({{"status", "alive"}}); }

Reply Readyz(ApiContext& c, const Call&) {
  Status status = c.store.CheckReady();
  {
    std::lock_guard<std::mutex> lock(c.readiness.mutex);
    if (!status.ok() && status.message() != c.readiness.status.message()) {
      Log(LogLevel::kWarning, "not ready", {{"cause", status.message()}});
    }
    c.readiness.checked = std::chrono::steady_clock::now();
    c.readiness.status = status;
  }
  return ReadinessReply(status);
}

std::optional<Reply> ReadyzFromMemory(ApiContext& c, const Call&) {
  std::lock_guard<std::mutex> lock(c.readiness.mutex);
  if (std::chrono::steady_clock::now() - c.readiness.checked > kReadinessFresh) return std::nullopt;
  return ReadinessReply(c.readiness.status);
}

Reply MetricsText(ApiContext& c, const Call&) {
  const ServerGauges server = c.options.server_gauges ? c.options.server_gauges() : ServerGauges{};
  const PartCounters parts{.db_write_waits = c.store.WriteWaits(),
                           .lookup_cache_evictions = c.lookups.Evictions(),
                           .fleet_reads = c.fleet.Reads()};
  return Reply::Content(c.metrics.Render(parts, server) + RenderProcessMetrics(),
                        "text/plain; version=0.0.4; charset=utf-8");
}

Reply OpenApi(ApiContext& c, const Call&) {
  return Reply::Content(c.options.openapi_json, "application/json");
}

Reply ProblemTypePage(ApiContext&, const Call& call) {
  const std::string& name = call.params["name"];
  for (const ProblemType& t : ProblemTypes()) {
    if (name != t.name) continue;
    return Reply::Content("/problems/" + name + ": " + std::to_string(t.status) + " " +
                              StatusTitle(t.status) + "\n\n" + t.meaning + "\n",
                          "text/plain; charset=utf-8");
  }
  std::string names;
  for (const ProblemType& t : ProblemTypes()) names += (names.empty() ? "" : ", ") + std::string(t.name);
  return Problem(Status::NotFound("no problem type " + text::Quote(name) + "; they are " + names));
}

// The dashboard is one page; its script reads the address to show a view. No key
// is needed for the page itself: it asks for one and calls the API with it.
Reply DashboardPage(ApiContext& c, const Call&) {
  const auto page = c.options.web_files.find("index.html");
  if (page == c.options.web_files.end()) {
    return Problem(Status::NotFound("this imucald was built without the dashboard (web/)"));
  }
  return std::move(Reply::Content(page->second, "text/html; charset=utf-8")
                       .Header("Content-Security-Policy",
                               "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'"));
}

Reply WebAsset(ApiContext& c, const Call& call) {
  const std::string& name = call.params["file"];
  const auto file = c.options.web_files.find(name);
  if (file == c.options.web_files.end() || name == "index.html") {
    return Problem(Status::NotFound("no dashboard file " + text::Quote(name)));
  }
  const auto ends = [&](const char* ext) {
    return name.size() > std::strlen(ext) &&
           name.compare(name.size() - std::strlen(ext), std::string::npos, ext) == 0;
  };
  return std::move(Reply::Content(file->second, ends(".js")    ? "text/javascript; charset=utf-8"
                                                : ends(".css") ? "text/css; charset=utf-8"
                                                : ends(".svg") ? "image/svg+xml"
                                                               : "text/plain; charset=utf-8")
                       .Header("Cache-Control", "no-cache"));
}

}  // namespace imucal::routes
