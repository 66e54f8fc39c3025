// Devices: the fleet list, one device, what it applies now (the lookup), its drift and
// its parameters against temperature.
#include <algorithm>

#include "api/drift.h"
#include "api/paging.h"
#include "api/routes.h"
#include "api/run_json.h"
#include "core/text_scan.h"

namespace imucal::routes {
namespace {

using nlohmann::json;

Result<ExportFormat> FormatOf(const Call& call) {
  const auto it = call.query.find("format");
  if (it == call.query.end()) return ExportFormat::kJson;
  Result<ExportFormat> format = ParseExportFormat(it->second);
  if (!format.ok()) return Status::Malformed("query parameter " + format.status().message());
  return format;
}

Reply LookupReply(const Lookup& lookup, const Call& call) {
  if (const auto match = call.Header("If-None-Match"); match && IfNoneMatch(*match, lookup.etag)) {
    return std::move(Reply::NotModified().Header("ETag", lookup.etag).Header("Cache-Control", "no-cache"));
  }
  return std::move(Reply::Content(lookup.body, lookup.content_type)
                       .Header("ETag", lookup.etag)
                       .Header("Cache-Control", "no-cache"));
}

// A document composed from the device's accepted runs (ComposeDrift, ComposeThermal).
Reply Composed(ApiContext& c, const Call& call,
               Result<std::optional<json>> (*compose)(Store&, const std::string&)) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<std::optional<json>> body = compose(c.store, *serial);
  if (!body.ok()) return Problem(body.status());
  if (!*body) return Problem(Status::NotFound("device " + *serial + " has no accepted run"));
  return Reply::Json(**body);
}

}  // namespace

Result<std::string> Serial(const Call& call) {
  const std::string& serial = call.params["serial"];
  const bool valid = !serial.empty() && serial.size() <= 64 &&
                     std::all_of(serial.begin(), serial.end(), [](char c) {
                       return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'Z') ||
                              (c >= 'a' && c <= 'z') || c == '.' || c == '_' || c == '-';
                     }) &&
                     serial.find_first_not_of('.') != std::string::npos;
  if (!valid) {
    return Status::Malformed("device serial " + text::Quote(serial) +
                             " is not valid: use 1 to 64 letters, digits, '.', '_' or '-', not "
                             "only dots");
  }
  return serial;
}

Reply ListDevices(ApiContext& c, const Call& call) {
  Result<PageRequest> page = ReadPage(call.query, c.options.max_page_size);
  if (!page.ok()) return Problem(page.status());
  Result<std::vector<DeviceRecord>> devices = c.store.ListDevices(page->limit, page->cursor);
  if (!devices.ok()) return Problem(devices.status());
  json list = json::array();
  for (const DeviceRecord& d : *devices) list.push_back(DeviceJson(d));
  const bool full = static_cast<int>(devices->size()) == page->limit;
  return Reply::Json(
      {{"devices", list}, {"next_cursor", full ? json(devices->back().serial) : json(nullptr)}});
}

Reply GetDevice(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<std::optional<DeviceRecord>> d = c.store.GetDevice(*serial);
  if (!d.ok()) return Problem(d.status());
  if (!*d) return Problem(Status::NotFound("no device " + *serial + " (it has no uploaded run)"));
  return Reply::Json(DeviceJson(**d));
}

Reply CurrentCalibration(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<ExportFormat> format = FormatOf(call);
  if (!format.ok()) return Problem(format.status());
  Result<std::shared_ptr<const Lookup>> lookup = c.lookups.Get(*serial, *format, call.version);
  if (!lookup.ok()) return Problem(lookup.status());
  return LookupReply(**lookup, call);
}

std::optional<Reply> CurrentCalibrationFromMemory(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<ExportFormat> format = FormatOf(call);
  if (!format.ok()) return Problem(format.status());
  const std::shared_ptr<const Lookup> lookup = c.lookups.Cached(*serial, *format, call.version);
  if (!lookup) return std::nullopt;
  return LookupReply(*lookup, call);
}

Reply Drift(ApiContext& c, const Call& call) { return Composed(c, call, ComposeDrift); }

Reply Thermal(ApiContext& c, const Call& call) { return Composed(c, call, ComposeThermal); }

}  // namespace imucal::routes
