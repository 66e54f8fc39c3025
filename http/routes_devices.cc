// Devices: the fleet list, one device, what it applies now (the lookup), its drift and
// its parameters against temperature.
#include <algorithm>

#include "core/messages.h"
#include "domain/calibration_due.h"
#include "domain/drift.h"
#include "domain/fleet.h"
#include "domain/json_text.h"
#include "domain/rfc3339.h"
#include "http/paging.h"
#include "http/routes.h"
#include "http/run_json.h"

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

// ?imu=, ?accel_id=, ?gyro_id= (ExportTarget): for the autopilots' files only.
Result<ExportTarget> TargetOf(const Call& call, ExportFormat format) {
  ExportTarget target;
  for (const char* field : kExportTargetFields) {
    const auto it = call.query.find(field);
    if (it == call.query.end()) continue;
    if (format != ExportFormat::kPx4 && format != ExportFormat::kArduPilot) {
      return Status::Malformed(std::string("query parameter ") + field +
                               " is for ?format=px4 and ?format=ardupilot only");
    }
    if (Status s = SetExportTarget(&target, field, it->second); !s.ok()) {
      return Status::Malformed(std::string("query parameter ") + field + " " + s.message());
    }
  }
  return target;
}

Reply LookupReply(const Lookup& lookup, const Call& call) {
  if (const auto match = call.Header("If-None-Match"); match && IfNoneMatch(*match, lookup.etag)) {
    return std::move(Reply::NotModified().Header("ETag", lookup.etag).Header("Cache-Control", "no-cache"));
  }
  Reply reply = Reply::Content(lookup.body, lookup.content_type);
  reply.Header("ETag", lookup.etag).Header("Cache-Control", "no-cache");
  if (!lookup.filename.empty()) {  // serials are letters, digits and "._-": no quoting
    reply.Header("Content-Disposition", "attachment; filename=\"" + lookup.filename + "\"");
  }
  return reply;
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

// ?due_before= (RFC 3339) and ?status= of the fleet list.
struct DeviceFilter {
  std::optional<double> due_before_unix_s;
  std::optional<std::string> status;
  bool any() const { return due_before_unix_s || status; }
  bool Matches(const CalibrationDue& due, double now_unix_s) const {
    if (status && due.StatusAt(now_unix_s) != *status) return false;
    if (due_before_unix_s && !(due.due_at_unix_s && *due.due_at_unix_s < *due_before_unix_s)) {
      return false;
    }
    return true;
  }
};

Result<DeviceFilter> ReadDeviceFilter(const QueryParams& query) {
  DeviceFilter f;
  if (const auto it = query.find("due_before"); it != query.end()) {
    Result<double> t = ParseRfc3339(it->second);
    if (!t.ok()) return Status::Malformed("query parameter due_before: " + t.status().message());
    f.due_before_unix_s = *t;
  }
  if (const auto it = query.find("status"); it != query.end()) {
    if (!IsCalibrationStatus(it->second)) {
      return Status::Malformed("query parameter status " + text::Quote(it->second) +
                               " is not one of failed, overdue, uncalibrated, current");
    }
    f.status = it->second;
  }
  return f;
}

// The device's JSON with where its calibration stands (domain/calibration_due.h).
json DeviceWithDue(const DeviceRecord& d, const CalibrationDue& due, double now) {
  json device = DeviceJson(d);
  device.update(DueJson(due, now));
  return device;
}

// A page of the devices that match `filter`, from the fleet at the request's
// version: no store read when another request read it at that version.
Reply FilteredDevices(ApiContext& c, const Call& call, const PageRequest& page,
                      const DeviceFilter& filter) {
  Result<std::shared_ptr<const std::vector<FleetDevice>>> fleet = c.fleet.Devices(call.version);
  if (!fleet.ok()) return Problem(fleet.status());
  const std::vector<FleetDevice>& devices = **fleet;
  const double now = c.Now();
  auto it = devices.begin();
  if (page.cursor) {
    it = std::upper_bound(devices.begin(), devices.end(), *page.cursor,
                          [](const std::string& serial, const FleetDevice& d) {
                            return serial < d.record.serial;
                          });
  }
  json list = json::array();
  std::optional<std::string> last_read;
  for (; it != devices.end() && list.size() < static_cast<std::size_t>(page.limit); ++it) {
    last_read = it->record.serial;
    if (filter.Matches(it->due, now)) list.push_back(DeviceWithDue(it->record, it->due, now));
  }
  const bool more = it != devices.end();
  return Reply::Json({{"devices", list}, {"next_cursor", more ? json(*last_read) : json(nullptr)}});
}

}  // namespace

Result<std::string> PathName(const Call& call, const char* param, const char* what) {
  const std::string& name = call.params[param];
  const bool valid = !name.empty() && name.size() <= 64 &&
                     std::all_of(name.begin(), name.end(), [](char c) {
                       return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'Z') ||
                              (c >= 'a' && c <= 'z') || c == '.' || c == '_' || c == '-';
                     }) &&
                     name.find_first_not_of('.') != std::string::npos;
  if (!valid) {
    return Status::Malformed(std::string(what) + " " + text::Quote(name) +
                             " is not valid: use 1 to 64 letters, digits, '.', '_' or '-', not "
                             "only dots");
  }
  return name;
}

Result<std::string> Serial(const Call& call) { return PathName(call, "serial", "device serial"); }

Reply ListDevices(ApiContext& c, const Call& call) {
  Result<PageRequest> page = ReadPage(call.query, c.options.max_page_size);
  if (!page.ok()) return Problem(page.status());
  Result<DeviceFilter> filter = ReadDeviceFilter(call.query);
  if (!filter.ok()) return Problem(filter.status());
  // A filtered page holds `limit` matches, and its cursor is the last serial read.
  if (filter->any()) return FilteredDevices(c, call, *page, *filter);
  Result<std::vector<DeviceRecord>> devices = c.store.ListDevices(page->limit, page->cursor);
  if (!devices.ok()) return Problem(devices.status());
  const double now = c.Now();
  json list = json::array();
  for (const DeviceRecord& d : *devices) {
    Result<CalibrationDue> due = DeviceDue(c.store, d);
    if (!due.ok()) return Problem(due.status());
    list.push_back(DeviceWithDue(d, *due, now));
  }
  const bool more = static_cast<int>(devices->size()) == page->limit;
  return Reply::Json(
      {{"devices", list}, {"next_cursor", more ? json(devices->back().serial) : json(nullptr)}});
}

Reply Fleet(ApiContext& c, const Call& call) {
  Result<std::shared_ptr<const std::string>> body = c.fleet.Body(call.version, c.Now());
  if (!body.ok()) return Problem(body.status());
  return Reply::Content(**body, "application/json");
}

Reply GetDevice(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<std::optional<DeviceRecord>> d = c.store.GetDevice(*serial);
  if (!d.ok()) return Problem(d.status());
  if (!*d) return Problem(Status::NotFound("no device " + *serial + " (it has no uploaded run)"));
  Result<CalibrationDue> due = DeviceDue(c.store, **d);
  if (!due.ok()) return Problem(due.status());
  return Reply::Json(DeviceWithDue(**d, *due, c.Now()));
}

Reply CurrentCalibration(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<ExportFormat> format = FormatOf(call);
  if (!format.ok()) return Problem(format.status());
  Result<ExportTarget> target = TargetOf(call, *format);
  if (!target.ok()) return Problem(target.status());
  Result<std::shared_ptr<const Lookup>> lookup = c.lookups.Get(*serial, *format, *target, call.version);
  if (!lookup.ok()) return Problem(lookup.status());
  return LookupReply(**lookup, call);
}

std::optional<Reply> CurrentCalibrationFromMemory(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<ExportFormat> format = FormatOf(call);
  if (!format.ok()) return Problem(format.status());
  Result<ExportTarget> target = TargetOf(call, *format);
  if (!target.ok()) return Problem(target.status());
  const std::shared_ptr<const Lookup> lookup = c.lookups.Cached(*serial, *format, *target, call.version);
  if (!lookup) return std::nullopt;
  return LookupReply(*lookup, call);
}

Reply Drift(ApiContext& c, const Call& call) { return Composed(c, call, ComposeDrift); }

Reply Thermal(ApiContext& c, const Call& call) { return Composed(c, call, ComposeThermal); }

}  // namespace imucal::routes
