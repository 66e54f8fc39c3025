// Lookup composition and its cache.
#include "domain/lookup.h"

#include <tuple>
#include <vector>

#include "core/number_parse.h"
#include "domain/digest.h"
#include "domain/json_text.h"
#include "domain/rfc3339.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

std::string CacheKey(const std::string& serial, ExportFormat format) {
  return serial + '\n' + std::string(Name(format));
}

// Only the files without ids or instance are kept: a client choosing ids (2^24
// each) could otherwise fill the cache and evict every device's kept lookup, the
// one served while the store is unreachable. One with them is built per request.
bool Cacheable(const ExportTarget& target) {
  return target.imu == 0 && !target.accel_id && !target.gyro_id;
}

Lookup Tagged(std::string body, std::string content_type) {
  Lookup lookup{std::move(body), "", std::move(content_type)};
  lookup.etag = '"';
  lookup.etag += std::string_view(Sha256Hex(lookup.body)).substr(0, 32);
  lookup.etag += '"';
  return lookup;
}

// An export, tagged by what it sets (ExportSettingsTag).
Lookup TaggedExport(std::string body, std::string content_type) {
  Lookup lookup{std::move(body), "", std::move(content_type)};
  lookup.etag = ExportSettingsTag(lookup.body);
  return lookup;
}

// Where a part comes from; temperature_c: the run's mean temperature (null when
// its files had none, or for a thermal run, which covers a range).
json Source(const StoredRun& r, const json& document) {
  return {{"run_id", std::to_string(r.run_id)},
          {"kind", r.kind},
          {"source", r.released ? "released" : "latest_accepted"},
          {"recorded_at", FormatRfc3339(r.recorded_at_unix_s)},
          {"temperature_c", document.value("temperature_c", json(nullptr))}};
}

}  // namespace

Result<std::optional<json>> ComposeLookup(Store& store, const std::string& serial) {
  struct Current {
    const RunKind* kind;
    StoredRun run;
    json document;
  };
  std::vector<Current> current;
  for (const RunKind* kind : RunKinds()) {
    Result<std::optional<StoredRun>> run = store.CurrentRun(serial, std::string(kind->name()));
    if (!run.ok()) return run.status();
    if (!*run) continue;
    json doc = json::parse((*run)->calibration_json, nullptr, false);
    if (!doc.is_object()) {
      return Status::Internal("run " + std::to_string((*run)->run_id) + " has no readable document");
    }
    current.push_back({kind, std::move(**run), std::move(doc)});
  }
  struct Chosen {
    const Current* from = nullptr;
    json part;
  };
  const auto choose = [&](Part part) {
    Chosen best;
    for (const Current& c : current) {
      std::optional<json> p = c.kind->LookupPart(part, c.document);
      if (!p) continue;
      const auto key = [part](const Current& x) {
        return std::make_tuple(x.kind->rank(part), x.run.released, x.run.recorded_at_unix_s);
      };
      if (best.from == nullptr || key(c) > key(*best.from)) best = {&c, std::move(*p)};
    }
    return best;
  };
  const Chosen accel = choose(Part::kAccelerometer);
  if (accel.from == nullptr) return std::optional<json>();
  const Chosen gyro = choose(Part::kGyroscope);
  const Chosen noise = choose(Part::kNoise);
  const Chosen thermal = choose(Part::kThermal);
  const StoredRun& run = accel.from->run;
  const json accel_source = Source(run, accel.from->document);
  json body = {{"device", serial},
               {"run_id", std::to_string(run.run_id)},
               {"source", run.released ? "released" : "latest_accepted"},
               {"recorded_at", FormatRfc3339(run.recorded_at_unix_s)},
               {"mode", accel.from->document["mode"]},
               {"gravity_m_s2", accel.from->document["gravity_m_s2"]},
               {"accelerometer", accel.part},
               {"gyroscope", gyro.from ? gyro.part : json(nullptr)},
               {"noise", noise.from ? noise.part : json(nullptr)},
               {"thermal", thermal.from ? thermal.part : json(nullptr)},
               {"calibration_temperature_c", accel_source["temperature_c"]},
               {"sources", {{"accelerometer", accel_source}}}};
  for (const auto& [part, chosen] : {std::pair{"gyroscope", &gyro}, std::pair{"noise", &noise},
                                     std::pair{"thermal", &thermal}}) {
    if (chosen->from) body["sources"][part] = Source(chosen->from->run, chosen->from->document);
  }
  return std::optional<json>(std::move(body));
}

std::shared_ptr<const Lookup> Lookups::Cached(const std::string& serial, ExportFormat format,
                                              const ExportTarget& target, std::int64_t version) {
  if (!Cacheable(target)) return nullptr;
  return cache_.Get(version, CacheKey(serial, format)).value_or(nullptr);
}

Result<std::shared_ptr<const Lookup>> Lookups::Get(const std::string& serial, ExportFormat format,
                                                   const ExportTarget& target, std::int64_t version) {
  if (std::shared_ptr<const Lookup> cached = Cached(serial, format, target, version)) return cached;
  const bool kept = Cacheable(target);
  Result<Lookup> built = Build(serial, format, target);
  if (!built.ok()) {
    // The database unreachable: nobody can change what a device applies through
    // it either, so what this replica last served stands (stale-if-error).
    if (kept && built.status().code() == StatusCode::kUnavailable) {
      if (std::optional<std::shared_ptr<const Lookup>> last = cache_.LastKnown(CacheKey(serial, format))) {
        return *last;
      }
    }
    return built.status();
  }
  auto lookup = std::make_shared<const Lookup>(std::move(built.value()));
  if (kept) cache_.Put(version, CacheKey(serial, format), lookup);
  return lookup;
}

Result<Lookup> Lookups::Build(const std::string& serial, ExportFormat format,
                              const ExportTarget& target) {
  if (format == ExportFormat::kCsv) {
    // The whole history, newest first, page by page.
    std::vector<StoredRun> runs;
    std::optional<RunCursor> cursor;
    for (;;) {
      Result<std::vector<StoredRun>> page = store_.ListRuns(serial, 1000, cursor);
      if (!page.ok()) return page.status();
      if (page->empty()) break;
      cursor = RunCursor{page->back().recorded_at_unix_s, page->back().run_id};
      runs.insert(runs.end(), page->begin(), page->end());
    }
    if (runs.empty()) return Status::NotFound("device " + serial + " has no run");
    Lookup csv = Tagged(HistoryCsv(runs), "text/csv; charset=utf-8");
    csv.filename = DownloadName(serial, format);
    return csv;
  }
  Result<std::optional<json>> body = ComposeLookup(store_, serial);
  if (!body.ok()) return body.status();
  if (!*body) {
    return Status::NotFound("device " + serial + " has no accepted run that calibrates its "
                            "accelerometer (" + KindsSupplying(Part::kAccelerometer) + ")");
  }
  if (format == ExportFormat::kJson) return Tagged(Dump(**body), "application/json");
  Result<Exported> exported = ExportLookup(**body, format, target);
  if (!exported.ok()) return exported.status();
  Lookup file = TaggedExport(exported->body, exported->content_type);
  file.filename = DownloadName(serial, format);
  return file;
}

std::string ExportSettingsTag(std::string_view body) {
  std::string settings;
  for (std::size_t pos = 0; pos < body.size();) {
    const std::size_t end = std::min(body.find('\n', pos), body.size());
    const std::string_view line = body.substr(pos, end - pos);
    if (!line.starts_with('#')) settings.append(line).push_back('\n');
    pos = end + 1;
  }
  return "W/\"" + Sha256Hex(settings).substr(0, 32) + '"';
}

bool IfNoneMatch(std::string_view header, std::string_view etag) {
  if (etag.starts_with("W/")) etag.remove_prefix(2);
  for (std::size_t pos = 0; pos < header.size();) {
    const std::size_t comma = std::min(header.find(',', pos), header.size());
    std::string_view tag = text::Trim(header.substr(pos, comma - pos));
    pos = comma + 1;
    if (tag == "*") return true;
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    if (tag == etag) return true;
  }
  return false;
}

}  // namespace imucal
