// Runs: uploads and calibrations, a device's history, one run, release and
// reject, and a run's recorded samples.
#include <cmath>

#include "core/messages.h"
#include "core/number_parse.h"
#include "core/outliers.h"
#include "core/units.h"
#include "core/xsens_reader.h"
#include "domain/rfc3339.h"
#include "domain/run_digest.h"
#include "http/edge_status.h"
#include "http/paging.h"
#include "http/routes.h"
#include "http/run_json.h"

namespace imucal::routes {
namespace {

using nlohmann::json;

Result<UploadRequest> ReadUpload(const Call& call) {
  if (ContentTypeIs(call, "multipart/form-data")) return ReadMultipartUpload(call.parts);
  if (ContentTypeIs(call, "application/json")) return ReadJsonUpload(call.body);
  return Status::Of(edge::kUnsupportedMedia,
                    "Content-Type " + text::Quote(call.Header("Content-Type").value_or("")) +
                        " is not accepted: send the recordings as multipart/form-data, or pose "
                        "summaries as application/json");
}

// How far a run's recorded_at may be ahead of the server's clock (a lab machine's
// clock a little fast); beyond it the run would stay the latest forever.
constexpr double kRecordedAtSkew_s = 3600;

// recorded_at within 1970-01-01 and now plus kRecordedAtSkew_s.
Status CheckRecordedAt(double recorded_at, double now) {
  if (recorded_at < 0) {
    return Status::InvalidInput("field recorded_at: " + FormatRfc3339(recorded_at) +
                                " is before 1970-01-01T00:00:00Z")
        .At("/recorded_at");
  }
  if (recorded_at > now + kRecordedAtSkew_s) {
    return Status::InvalidInput("field recorded_at: " + FormatRfc3339(recorded_at) +
                                " is later than the server's clock (" + FormatRfc3339(now) +
                                ") by more than an hour: a run is uploaded after it is recorded")
        .At("/recorded_at");
  }
  return Status::Ok();
}

Result<ComputedUpload> ReadAndCompute(ApiContext& c, const Call& call, const LabContextSource& lab,
                                      UploadRequest* request) {
  Result<UploadRequest> read = ReadUpload(call);
  if (!read.ok()) return read.status();
  *request = std::move(read.value());
  Result<ComputedUpload> computed = ComputeUpload(*request, lab);
  if (!computed.ok()) c.metrics.RecordCalibrationFailure();
  return computed;
}

// The device's profile and the calibration it applies now, read when its new
// run's kind asks (with the product code of the run's recordings).
LabContextSource DeviceLab(ApiContext& c, const std::string& serial) {
  return [&c, serial](const std::string& product_code) -> Result<LabContext> {
    LabContext lab;
    Result<std::optional<EffectiveProfile>> profile = DeviceProfile(c.store, serial, product_code);
    if (!profile.ok()) return profile.status();
    lab.profile = std::move(profile.value());
    Result<std::optional<json>> lookup = ComposeLookup(c.store, serial);
    if (!lookup.ok()) return lookup.status();
    if (*lookup) {
      Result<SensorCorrections> applied = CorrectionsFromJson(**lookup, "the device's calibration");
      if (!applied.ok()) return applied.status();
      lab.applied = *applied;
      lab.applied_sources = (**lookup)["sources"];
    }
    return lab;
  };
}


// The run after a release or reject changed it.
Reply Changed(ApiContext& c, const StoredRun& before) {
  Result<std::optional<StoredRun>> run = c.store.GetRun(before.device, before.run_id);
  if (!run.ok()) return Problem(run.status());
  if (!*run) return Problem(Status::Internal("a run vanished after a change"));
  return Reply::Json(RunJson(**run, true));
}

}  // namespace

bool ContentTypeIs(const Call& call, std::string_view type) {
  const std::string_view value = call.Header("Content-Type").value_or("");
  return value.size() >= type.size() && EqualsNoCase(value.substr(0, type.size()), type) &&
         (value.size() == type.size() || value[type.size()] == ';' || value[type.size()] == ' ');
}

Result<StoredRun> NamedRun(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return serial.status();
  const std::string& id_text = call.params["run_id"];
  const std::optional<std::int64_t> id = ParseWholeNumber(id_text);
  const auto missing = [&] {
    return Status::NotFound("device " + *serial + " has no run " + text::Quote(id_text));
  };
  if (!id) return missing();
  Result<std::optional<StoredRun>> run = c.store.GetRun(*serial, *id);
  if (!run.ok()) return run.status();
  if (!*run) return missing();
  return std::move(**run);
}

Reply Upload(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  UploadRequest request;
  Result<ComputedUpload> computed = ReadAndCompute(c, call, DeviceLab(c, *serial), &request);
  if (!computed.ok()) return Problem(computed.status());
  const ComputedRun& run = computed->run;
  if (!run.device_id.empty() && run.device_id != *serial) {
    return Problem(Status::InvalidInput("the recordings' DeviceId " + run.device_id +
                                        " is not the device in the path, " + *serial +
                                        ": upload them to /v1/devices/" + run.device_id +
                                        "/runs, or check the files"));
  }
  const double now = c.Now();
  if (const std::optional<double> recorded_at = request.fields.Time("recorded_at")) {
    if (Status s = CheckRecordedAt(*recorded_at, now); !s.ok()) return Problem(s);
  }
  NewRun stored;
  stored.device = *serial;
  stored.kind = std::string(request.kind->name());
  stored.mode = run.document.value("mode", "standard");
  stored.content_sha256 = computed->content_sha256;
  stored.recorded_at_unix_s = request.fields.Time("recorded_at").value_or(now);
  stored.uploaded_at_unix_s = now;
  stored.operator_name = request.fields.Text("operator").value_or("");
  stored.rig = request.fields.Text("rig").value_or("");
  stored.notes = request.fields.Text("notes").value_or("");
  stored.inputs_json = Dump(computed->inputs);
  stored.calibration_json = Dump(run.document);
  stored.digest_json = DigestJson(stored.kind, run.document);
  stored.positions = run.positions;
  stored.raw_files = std::move(request.files);
  stored.actor = call.actor;
  Result<Store::Inserted> inserted = c.store.InsertRun(stored);
  if (!inserted.ok()) return Problem(inserted.status());
  const json body = RunJson(inserted->run, true);
  if (inserted->created) return Reply::Created(body, RunPath(inserted->run));
  return std::move(Reply::Json(body).Header("Location", RunPath(inserted->run)));
}

Reply Calibrate(ApiContext& c, const Call& call) {
  UploadRequest request;
  Result<ComputedUpload> computed = ReadAndCompute(c, call, nullptr, &request);
  if (!computed.ok()) return Problem(computed.status());
  json body = computed->run.document;
  body["content_sha256"] = computed->content_sha256;
  body["inputs"] = computed->inputs;
  return Reply::Json(body);
}

Reply ListRuns(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<PageRequest> page = ReadPage(call.query, c.options.max_page_size);
  if (!page.ok()) return Problem(page.status());
  std::optional<RunCursor> cursor;
  if (page->cursor) {
    Result<RunCursor> decoded = DecodeRunCursor(*page->cursor);
    if (!decoded.ok()) return Problem(decoded.status());
    cursor = *decoded;
  }
  Result<std::vector<StoredRun>> runs = c.store.ListRuns(*serial, page->limit, cursor);
  if (!runs.ok()) return Problem(runs.status());
  json list = json::array();
  for (const StoredRun& r : *runs) list.push_back(RunJson(r, false));
  const bool full = static_cast<int>(runs->size()) == page->limit;
  return Reply::Json({{"device", *serial},
                      {"runs", list},
                      {"next_cursor", full ? json(EncodeRunCursor(runs->back())) : json(nullptr)}});
}

Reply GetRun(ApiContext& c, const Call& call) {
  Result<StoredRun> run = NamedRun(c, call);
  if (!run.ok()) return Problem(run.status());
  return Reply::Json(RunJson(*run, true));
}

Reply Release(ApiContext& c, const Call& call) {
  Result<StoredRun> run = NamedRun(c, call);
  if (!run.ok()) return Problem(run.status());
  if (Status s = c.store.Release(run->device, run->run_id, call.actor); !s.ok()) return Problem(s);
  return Changed(c, *run);
}

Reply Reject(ApiContext& c, const Call& call) {
  Result<StoredRun> run = NamedRun(c, call);
  if (!run.ok()) return Problem(run.status());
  const json body = json::parse(call.body, nullptr, false);
  if (body.is_discarded() || !body.is_object() || !body.contains("reason") ||
      !body["reason"].is_string() || text::Trim(body["reason"].get<std::string>()).empty()) {
    return Problem(Status::Malformed("a reject needs a JSON body {\"reason\": \"...\"} saying why"));
  }
  const std::string reason = body["reason"];
  if (reason.size() > 4096) {
    return Problem(Status::InvalidInput("the reason is " + std::to_string(reason.size()) +
                                        " bytes long; at most 4096 are accepted"));
  }
  if (Status s = c.store.Reject(run->device, run->run_id, reason, call.actor); !s.ok()) {
    return Problem(s);
  }
  return Changed(c, *run);
}

// A run's uploaded recording, each channel before and after the seed's outlier
// filter (the report's Figure 1), at most kMaxPoints samples per channel. The
// recording is read from the store three times in pieces (the filter's three
// passes: its mean, its spread, then the verdicts), and never held whole: what a
// request holds is the points it answers with.
Reply RunSamples(ApiContext& c, const Call& call) {
  Result<StoredRun> run = NamedRun(c, call);
  if (!run.ok()) return Problem(run.status());
  const std::string id_text = std::to_string(run->run_id);
  const auto file_param = call.query.find("file");
  if (file_param == call.query.end()) {
    return Problem(Status::Malformed("query parameter file is missing: give one of the run's "
                                     "recordings (inputs.files[].name)"));
  }
  const std::string& file = file_param->second;
  const RunKind* kind = FindKind(run->kind);
  if (kind == nullptr || !kind->has_xsens_recordings()) {
    return Problem(Status::InvalidInput("samples are shown for Xsens recordings; run " + id_text +
                                        " is a " + run->kind + " run of other files"));
  }
  const json options = json::parse(run->inputs_json)["options"];
  InputUnits units;
  // The units the run was computed with (stored, so valid).
  if (Result<AccelUnit> a = ParseAccelUnit(options.value("accel_unit", "m/s2")); a.ok()) units.accel = *a;
  if (Result<GyroUnit> g = ParseGyroUnit(options.value("gyro_unit", "rad/s")); g.ok()) units.gyro = *g;
  const double threshold = options.value("outlier_threshold", 2.5);
  // One pass: every row of the recording, in order, to `rows`.
  const auto pass = [&](const std::function<void(const Recording& rows)>& rows) -> Status {
    XsensTextReader reader(file, units, {.time = ReadColumns::Time::kSkip});
    Result<bool> found = c.store.ReadRawFile(run->device, run->run_id, file, [&](std::string_view piece) {
      if (Status s = reader.Add(piece); !s.ok()) return Status::Internal(s.message());  // stored valid
      rows(reader.TakeRows());
      return Status::Ok();
    });
    if (!found.ok()) return found.status();
    if (!*found) return Status::NotFound("run " + id_text + " has no recording " + text::Quote(file));
    Result<Recording> rest = reader.Finish();
    if (!rest.ok()) return Status::Internal(rest.status().message());
    rows(*rest);
    return Status::Ok();
  };
  std::vector<ZScorePasses> filters(kChannelCount, ZScorePasses(threshold));
  std::size_t n = 0;
  bool temperatures = true;  // every row has one
  Status read = pass([&](const Recording& rows) {
    for (int ch = 0; ch < kChannelCount; ++ch) {
      for (double v : rows.channels[ch]) filters[ch].AddToMean(v);
    }
    n += rows.size();
    temperatures = temperatures && rows.temperature_c.size() == rows.size();
  });
  if (!read.ok()) return Problem(read);
  constexpr std::size_t kMaxPoints = 20000;
  const std::size_t stride = (n + kMaxPoints - 1) / kMaxPoints;
  std::vector<std::vector<double>> points(kChannelCount);
  std::vector<double> temperature_points;
  std::size_t row = 0;
  read = pass([&](const Recording& rows) {
    for (int ch = 0; ch < kChannelCount; ++ch) {
      for (double v : rows.channels[ch]) filters[ch].AddToSpread(v);
    }
    for (std::size_t i = (stride - row % stride) % stride; i < rows.size(); i += stride) {
      for (int ch = 0; ch < kChannelCount; ++ch) points[ch].push_back(rows.channels[ch][i]);
      if (temperatures) temperature_points.push_back(rows.temperature_c[i]);
    }
    row += rows.size();
  });
  if (!read.ok()) return Problem(read);
  for (ZScorePasses& f : filters) f.EndSpread();
  std::vector<std::size_t> dropped(kChannelCount, 0);
  read = pass([&](const Recording& rows) {
    for (int ch = 0; ch < kChannelCount; ++ch) {
      for (double v : rows.channels[ch]) dropped[ch] += !std::isnan(v) && !filters[ch].Kept(v);
    }
  });
  if (!read.ok()) return Problem(read);
  json channels = json::object();
  for (int ch = 0; ch < kChannelCount; ++ch) {
    json values = json::array(), keep = json::array();
    for (double v : points[ch]) {
      values.push_back(std::isfinite(v) ? json(v) : json(nullptr));
      keep.push_back(filters[ch].Kept(v));
    }
    const double mean = filters[ch].count() > 0 ? filters[ch].mean() : 0.0;
    channels[kChannelNames[ch]] = {{"unit", ch < 3 ? "m/s2" : "rad/s"}, {"outliers", dropped[ch]},
                                   {"mean", mean},  {"values", values},
                                   {"kept", keep}};
  }
  json temperature = nullptr;  // the file's Temperature column, when it has one
  if (temperatures) temperature = temperature_points;
  return Reply::Json({{"run_id", id_text}, {"file", file}, {"samples", n}, {"stride", stride},
                      {"threshold", threshold}, {"channels", channels}, {"temperature_c", temperature}});
}

}  // namespace imucal::routes
