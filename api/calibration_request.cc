// Request parsing and the calibration pipeline behind POST /v1/calibrate and uploads.
#include "api/calibration_request.h"

#include <algorithm>
#include <functional>

#include "api/calibration_json.h"
#include "api/noise_json.h"
#include "api/keys.h"
#include "api/rfc3339.h"
#include "core/allan.h"
#include "core/earth.h"
#include "core/multi_position.h"
#include "core/rate_table.h"
#include "core/sensor_series.h"
#include "core/text_scan.h"
#include "core/units.h"
#include "core/xsens_reader.h"

namespace imucal {
namespace {

using nlohmann::json;

constexpr const char* kFields[] = {
    "kind",        "mode",     "latitude_deg", "height_m", "gravity_m_s2", "gyro_unit",
    "accel_unit",  "outlier_threshold", "recorded_at", "operator", "rig", "notes",
    "manifest",    "rate_hz",  "accel_file", "gyro_file", "init_static_s"};

std::string KnownFields() {
  std::string s;
  for (const char* f : kFields) s += (s.empty() ? "" : ", ") + std::string(f);
  return s;
}

// Reads the option fields from a source that yields each field's text (multipart)
// or JSON value.
using NumberField = std::function<Result<std::optional<double>>(const char*)>;
using TextField = std::function<Result<std::optional<std::string>>(const char*)>;

Result<std::vector<ManifestEntry>> ParseManifest(const std::string& manifest_json) {
  const json doc = json::parse(manifest_json, nullptr, false);
  if (doc.is_discarded() || !doc.is_array() || doc.empty()) {
    return Status::InvalidInput("field manifest must be a non-empty JSON array of {\"file\", "
                                "\"axis\", \"rate_deg_s\"}");
  }
  std::vector<ManifestEntry> entries;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const json& e = doc[i];
    const std::string where = "manifest[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("file") || !e["file"].is_string()) {
      return Status::InvalidInput("field " + where + ".file must name an uploaded recording");
    }
    ManifestEntry entry;
    entry.file = e["file"].get<std::string>();
    const std::optional<Orientation> axis =
        e.contains("axis") && e["axis"].is_string() ? ParseOrientation(e["axis"].get<std::string>())
                                                    : std::nullopt;
    if (!axis) {
      return Status::InvalidInput("field " + where + ".axis must be one of +x -x +y -y +z -z "
                                  "(the IMU axis pointing up along the table axis)");
    }
    entry.axis = *axis;
    if (!e.contains("rate_deg_s") || !e["rate_deg_s"].is_number()) {
      return Status::InvalidInput("field " + where + ".rate_deg_s must be a number (the "
                                  "commanded rate, counterclockwise seen from above)");
    }
    entry.rate_deg_s = e["rate_deg_s"].get<double>();
    for (const ManifestEntry& other : entries) {
      if (other.file == entry.file) {
        return Status::InvalidInput("field " + where + ": file " + text::Quote(entry.file) +
                                    " is listed twice");
      }
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

Status ReadOptions(const TextField& text, const NumberField& number, CalibrationRequest* r) {
  struct Target {
    const char* field;
    double* value;
  };
  for (const Target& t : {Target{"latitude_deg", &r->calibration.latitude_deg},
                          Target{"height_m", &r->calibration.height_m},
                          Target{"outlier_threshold", &r->summary.outlier_threshold}}) {
    Result<std::optional<double>> v = number(t.field);
    if (!v.ok()) return v.status();
    if (*v) *t.value = **v;
  }
  Result<std::optional<double>> g = number("gravity_m_s2");
  if (!g.ok()) return g.status();
  r->calibration.gravity_m_s2 = *g;

  Result<std::optional<std::string>> kind = text("kind");
  if (!kind.ok()) return kind.status();
  if (*kind) r->kind = **kind;
  if (r->kind != "six_position" && r->kind != "allan" && r->kind != "rate_table" &&
      r->kind != "multi_position") {
    return Status::InvalidInput("field kind: '" + r->kind +
                                "' is not one of six_position, allan, rate_table, multi_position");
  }
  const auto parse = [&](const char* field, auto parser, auto* target) -> Status {
    Result<std::optional<std::string>> v = text(field);
    if (!v.ok()) return v.status();
    if (!*v) return Status::Ok();
    auto parsed = parser(**v);
    if (!parsed.ok()) return parsed.status().WithContext(std::string("field ") + field);
    *target = *parsed;
    return Status::Ok();
  };
  if (Status s = parse("mode", ParseMode, &r->calibration.mode); !s.ok()) return s;
  // Raw ADC counts: the multi-position fit finds their scale.
  for (auto [field, counts] : {std::pair{"gyro_unit", &r->gyro_counts},
                               std::pair{"accel_unit", &r->accel_counts}}) {
    Result<std::optional<std::string>> v = text(field);
    if (!v.ok()) return v.status();
    if (*v && **v == "counts") {
      if (r->kind != "multi_position") {
        return Status::InvalidInput(std::string("field ") + field + ": counts are for kind "
                                    "multi_position, whose fit finds their scale");
      }
      *counts = true;
    }
  }
  if (!r->gyro_counts) {
    if (Status s = parse("gyro_unit", ParseGyroUnit, &r->units.gyro); !s.ok()) return s;
  }
  if (!r->accel_counts) {
    if (Status s = parse("accel_unit", ParseAccelUnit, &r->units.accel); !s.ok()) return s;
  }
  for (auto [field, target] : {std::pair{"accel_file", &r->accel_file},
                               std::pair{"gyro_file", &r->gyro_file}}) {
    Result<std::optional<std::string>> v = text(field);
    if (!v.ok()) return v.status();
    if (*v) {
      if (r->kind != "multi_position") {
        return Status::InvalidInput(std::string("field ") + field + " is for kind multi_position");
      }
      *target = **v;
    }
  }
  Result<std::optional<double>> init = number("init_static_s");
  if (!init.ok()) return init.status();
  if (*init) {
    if (!(**init > 0)) return Status::InvalidInput("field init_static_s must be positive");
    r->init_static_s = **init;
  }
  if (r->kind != "six_position" && r->calibration.mode == Mode::kSeed) {
    return Status::InvalidInput("field mode: seed is the six-position method of the seed "
                                "report; kind " + r->kind + " has only the standard mode");
  }
  Result<std::optional<double>> rate_hz = number("rate_hz");
  if (!rate_hz.ok()) return rate_hz.status();
  if (*rate_hz) {
    if (r->kind != "allan") return Status::InvalidInput("field rate_hz is for kind allan");
    if (!(**rate_hz > 0)) return Status::InvalidInput("field rate_hz must be positive");
    r->rate_hz = *rate_hz;
  }
  Result<std::optional<std::string>> manifest = text("manifest");
  if (!manifest.ok()) return manifest.status();
  if (*manifest) {
    if (r->kind != "rate_table") return Status::InvalidInput("field manifest is for kind rate_table");
    Result<std::vector<ManifestEntry>> entries = ParseManifest(**manifest);
    if (!entries.ok()) return entries.status();
    r->manifest = std::move(entries.value());
  } else if (r->kind == "rate_table") {
    return Status::InvalidInput("kind rate_table needs the field manifest: a JSON array of "
                                "{\"file\": ..., \"axis\": \"+z\", \"rate_deg_s\": 30}, one per "
                                "recording");
  }
  Result<std::optional<std::string>> recorded_at = text("recorded_at");
  if (!recorded_at.ok()) return recorded_at.status();
  if (*recorded_at) {
    Result<double> t = ParseRfc3339(**recorded_at);
    if (!t.ok()) return t.status().WithContext("field recorded_at");
    r->recorded_at_unix_s = *t;
  }
  for (auto [field, target] : {std::pair{"operator", &r->operator_name},
                               std::pair{"rig", &r->rig}, std::pair{"notes", &r->notes}}) {
    Result<std::optional<std::string>> v = text(field);
    if (!v.ok()) return v.status();
    if (*v) *target = **v;
  }
  return Status::Ok();
}

bool IsKnownField(const std::string& name) {
  return std::find_if(std::begin(kFields), std::end(kFields),
                      [&](const char* f) { return name == f; }) != std::end(kFields);
}

Result<Eigen::Vector3d> JsonVector(const json& pose, const char* field, std::size_t index) {
  const std::string where = "positions[" + std::to_string(index) + "]." + field;
  if (!pose.contains(field)) return Status::InvalidInput("field " + where + " is missing");
  const json& v = pose[field];
  if (!v.is_array() || v.size() != 3 ||
      !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); })) {
    return Status::InvalidInput("field " + where + " must be an array of 3 numbers");
  }
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

Result<PositionSummary> ReadPose(const json& pose, std::size_t index) {
  const std::string where = "positions[" + std::to_string(index) + "]";
  if (!pose.is_object()) return Status::InvalidInput("field " + where + " must be an object");
  PositionSummary p;
  p.file = pose.contains("file") && pose["file"].is_string() ? pose["file"].get<std::string>()
                                                             : where;
  if (pose.contains("orientation")) {
    const json& o = pose["orientation"];
    p.label = o.is_string() ? ParseOrientation(o.get<std::string>()) : std::nullopt;
    if (!p.label) {
      return Status::InvalidInput("field " + where + ".orientation must be one of +x -x +y -y +z -z");
    }
  }
  std::optional<std::size_t> samples;
  if (pose.contains("samples")) {
    if (!pose["samples"].is_number_integer() || pose["samples"].get<long long>() < 2) {
      return Status::InvalidInput("field " + where + ".samples must be a whole number >= 2");
    }
    samples = pose["samples"].get<std::size_t>();
    p.rows = *samples;
  }
  for (int sensor = 0; sensor < 2; ++sensor) {
    Result<Eigen::Vector3d> mean = JsonVector(pose, sensor ? "gyro_mean" : "accel_mean", index);
    if (!mean.ok()) return mean.status();
    std::optional<Eigen::Vector3d> std_dev;
    const char* std_field = sensor ? "gyro_std" : "accel_std";
    if (pose.contains(std_field)) {
      Result<Eigen::Vector3d> s = JsonVector(pose, std_field, index);
      if (!s.ok()) return s.status();
      std_dev = *s;
    }
    for (int a = 0; a < 3; ++a) {
      ChannelSummary& c = p.channels[3 * sensor + a];
      c.mean = (*mean)[a];
      if (std_dev) c.std = (*std_dev)[a];
      c.samples = samples;
      if (std_dev && samples) c.std_error = (*std_dev)[a] / std::sqrt(double(*samples));
    }
  }
  return p;
}

// The options that determine the result, in a canonical form: hashed for
// idempotency and stored with the run.
json OptionsJson(const CalibrationRequest& r) {
  json options = {{"kind", r.kind},
          {"mode", Name(r.calibration.mode)},
          {"latitude_deg", r.calibration.latitude_deg},
          {"height_m", r.calibration.height_m},
          {"gravity_m_s2", r.calibration.gravity_m_s2 ? json(*r.calibration.gravity_m_s2)
                                                       : json(nullptr)},
          {"gyro_unit", Name(r.units.gyro)},
          {"accel_unit", Name(r.units.accel)},
          {"outlier_threshold", r.summary.outlier_threshold}};
  if (r.kind == "allan") options["rate_hz"] = r.rate_hz ? json(*r.rate_hz) : json(nullptr);
  if (r.kind == "multi_position") {
    if (r.accel_counts) options["accel_unit"] = "counts";
    if (r.gyro_counts) options["gyro_unit"] = "counts";
    options["accel_file"] = r.accel_file;
    options["gyro_file"] = r.gyro_file;
    options["init_static_s"] = r.init_static_s;
  }
  if (r.kind == "rate_table") {
    json manifest = json::array();
    for (const ManifestEntry& e : r.manifest) {
      manifest.push_back({{"file", e.file}, {"axis", Name(e.axis)}, {"rate_deg_s", e.rate_deg_s}});
    }
    options["manifest"] = manifest;
  }
  return options;
}

}  // namespace

Result<CalibrationRequest> ParseMultipartRequest(const httplib::MultipartFormDataMap& parts) {
  CalibrationRequest r;
  std::map<std::string, std::string> fields;
  for (const auto& [part, data] : parts) {
    if (!data.filename.empty()) {
      r.files.push_back({data.filename, data.content, Sha256Hex(data.content)});
      continue;
    }
    if (!IsKnownField(part)) {
      return Status::InvalidInput("part '" + part + "' is neither a recording (a part with a " +
                                  "filename, as curl -F 'name=@file.txt' sends) nor a known " +
                                  "field (" + KnownFields() + ")");
    }
    if (fields.count(part)) return Status::InvalidInput("field " + part + " is given twice");
    fields[part] = data.content;
  }
  const TextField text = [&](const char* f) -> Result<std::optional<std::string>> {
    auto it = fields.find(f);
    if (it == fields.end()) return std::optional<std::string>();
    return std::optional<std::string>(it->second);
  };
  const NumberField number = [&](const char* f) -> Result<std::optional<double>> {
    auto it = fields.find(f);
    if (it == fields.end()) return std::optional<double>();
    double v;
    if (!text::ParseDouble(text::Trim(it->second), &v)) {
      return Status::InvalidInput("field " + std::string(f) + ": " + text::Quote(it->second) +
                                  " is not a number");
    }
    return std::optional<double>(v);
  };
  if (Status s = ReadOptions(text, number, &r); !s.ok()) return s;
  if (r.files.empty()) {
    return Status::InvalidInput("no recordings: send one part with a filename per recording "
                                "(curl -F 'a=@pose1.txt' ...)");
  }
  return r;
}

Result<CalibrationRequest> ParseJsonRequest(const std::string& body) {
  json doc = json::parse(body, nullptr, false);
  if (doc.is_discarded()) {
    return Status::InvalidInput("the body is not valid JSON");
  }
  if (!doc.is_object()) return Status::InvalidInput("the body must be a JSON object");
  for (const auto& [key, value] : doc.items()) {
    if (key != "positions" && !IsKnownField(key)) {
      return Status::InvalidInput("unknown field '" + key + "' (known: positions, " +
                                  KnownFields() + ")");
    }
  }
  CalibrationRequest r;
  const TextField text = [&](const char* f) -> Result<std::optional<std::string>> {
    if (!doc.contains(f) || doc[f].is_null()) return std::optional<std::string>();
    if (!doc[f].is_string()) return Status::InvalidInput("field " + std::string(f) + " must be a string");
    return std::optional<std::string>(doc[f].get<std::string>());
  };
  const NumberField number = [&](const char* f) -> Result<std::optional<double>> {
    if (!doc.contains(f) || doc[f].is_null()) return std::optional<double>();
    if (!doc[f].is_number()) return Status::InvalidInput("field " + std::string(f) + " must be a number");
    return std::optional<double>(doc[f].get<double>());
  };
  if (Status s = ReadOptions(text, number, &r); !s.ok()) return s;
  if (r.kind != "six_position") {
    return Status::InvalidInput("kind " + r.kind + " needs its recordings: send them as "
                                "multipart/form-data parts with filenames");
  }
  if (!doc.contains("positions") || !doc["positions"].is_array() || doc["positions"].empty()) {
    return Status::InvalidInput("field positions must be a non-empty array of pose summaries "
                                "({accel_mean, gyro_mean, accel_std?, gyro_std?, samples?})");
  }
  for (std::size_t i = 0; i < doc["positions"].size(); ++i) {
    Result<PositionSummary> p = ReadPose(doc["positions"][i], i);
    if (!p.ok()) return p.status();
    r.summaries.push_back(std::move(p.value()));
  }
  return r;
}

namespace {

// The recordings' DeviceId header, when one had it.
std::string DeviceIdOf(const std::vector<PositionSummary>& summaries) {
  for (const PositionSummary& p : summaries) {
    if (!p.device_id.empty()) return p.device_id;
  }
  return "";
}

Result<nlohmann::json> ComputeSixPosition(const CalibrationRequest& request,
                                          const std::vector<RecordingText>& texts,
                                          ComputedCalibration* out, json* identity) {
  std::vector<PositionSummary> summaries = request.summaries;
  if (!texts.empty()) {
    Result<std::vector<PositionSummary>> s =
        SummarizeRecordings(texts, request.units, request.summary);
    if (!s.ok()) return s.status();
    summaries = std::move(s.value());
  } else {
    json poses = json::array();
    for (const PositionSummary& p : summaries) {
      poses.push_back({{"accel_mean", {p.channels[0].mean, p.channels[1].mean, p.channels[2].mean}},
                       {"gyro_mean", {p.channels[3].mean, p.channels[4].mean, p.channels[5].mean}},
                       {"accel_std_error", {p.channels[0].std_error.value_or(-1),
                                            p.channels[1].std_error.value_or(-1),
                                            p.channels[2].std_error.value_or(-1)}},
                       {"gyro_std_error", {p.channels[3].std_error.value_or(-1),
                                           p.channels[4].std_error.value_or(-1),
                                           p.channels[5].std_error.value_or(-1)}}});
    }
    (*identity)["positions"] = poses;
    out->inputs["positions"] = poses.size();
  }
  out->device_id = DeviceIdOf(summaries);
  Result<SixPositionCalibration> cal =
      CalibrateSixPosition(std::move(summaries), request.calibration);
  if (!cal.ok()) return cal.status();
  return ToJson(*cal);
}

Result<nlohmann::json> ComputeAllan(const CalibrationRequest& request,
                                    const std::vector<RecordingText>& texts,
                                    ComputedCalibration* out) {
  if (texts.size() != 1) {
    return Status::InvalidInput("kind allan takes one recording (a long static one); got " +
                                std::to_string(texts.size()));
  }
  Result<Recording> recording = ReadXsensText(texts[0].text, texts[0].name, request.units);
  if (!recording.ok()) return recording.status();
  out->device_id = recording->device_id;
  Result<double> tau0 = request.rate_hz ? Result<double>(1 / *request.rate_hz)
                                        : SampleInterval(*recording);
  if (!tau0.ok()) return tau0.status().WithContext("field rate_hz is missing");
  Result<RecordingAllan> allan = AnalyzeRecordingAllan(*recording, *tau0);
  if (!allan.ok()) return allan.status();
  json doc = ToJson(*allan);
  doc["mode"] = "standard";
  return doc;
}

Result<nlohmann::json> ComputeRateTable(const CalibrationRequest& request,
                                        const std::vector<RecordingText>& texts,
                                        ComputedCalibration* out) {
  // Every recording is in the manifest and every manifest entry was uploaded.
  std::vector<const ManifestEntry*> entries;
  for (const RecordingText& t : texts) {
    const auto it = std::find_if(request.manifest.begin(), request.manifest.end(),
                                 [&](const ManifestEntry& e) { return e.file == t.name; });
    if (it == request.manifest.end()) {
      return Status::InvalidInput("recording " + text::Quote(t.name) + " is not in the manifest: "
                                  "give its axis and rate");
    }
    entries.push_back(&*it);
  }
  for (const ManifestEntry& e : request.manifest) {
    if (std::none_of(texts.begin(), texts.end(),
                     [&](const RecordingText& t) { return t.name == e.file; })) {
      return Status::InvalidInput("the manifest names " + text::Quote(e.file) +
                                  ", which was not uploaded");
    }
  }
  Result<std::vector<PositionSummary>> summaries =
      SummarizeRecordings(texts, request.units, RateStepSummaryOptions(request.summary));
  if (!summaries.ok()) return summaries.status();
  out->device_id = DeviceIdOf(*summaries);
  std::vector<RateStep> steps;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    steps.push_back({(*summaries)[i], entries[i]->axis, entries[i]->rate_deg_s * kRadPerDeg});
  }
  RateTableOptions options;
  options.latitude_deg = request.calibration.latitude_deg;
  Result<RateTableCalibration> cal = CalibrateRateTable(steps, options);
  if (!cal.ok()) return cal.status();
  json doc = ToJson(*cal, options.latitude_deg);
  doc["mode"] = "standard";
  return doc;
}

// The recording called `name`, or the only one when `name` is empty.
Result<const RecordingText*> Named(const std::vector<RecordingText>& texts,
                                   const std::string& name, const char* field) {
  if (name.empty()) {
    if (texts.size() == 1) return &texts[0];
    return Status::InvalidInput(std::string("kind multi_position with ") +
                                std::to_string(texts.size()) + " recordings: name the " +
                                (std::string(field) == "accel_file" ? "accelerometer" : "gyroscope") +
                                "'s with the field " + field);
  }
  for (const RecordingText& t : texts) {
    if (t.name == name) return &t;
  }
  return Status::InvalidInput(std::string("field ") + field + ": no recording called " +
                              text::Quote(name) + " was uploaded");
}

Result<nlohmann::json> ComputeMultiPosition(const CalibrationRequest& request,
                                            const std::vector<RecordingText>& texts,
                                            ComputedCalibration* out) {
  if (texts.empty() || texts.size() > 2) {
    return Status::InvalidInput("kind multi_position takes one recording with both sensors or "
                                "two (accel_file, gyro_file); got " + std::to_string(texts.size()));
  }
  Result<const RecordingText*> accel_text = Named(texts, request.accel_file, "accel_file");
  if (!accel_text.ok()) return accel_text.status();
  Result<const RecordingText*> gyro_text = Named(texts, request.gyro_file, "gyro_file");
  if (!gyro_text.ok()) return gyro_text.status();
  Result<TriaxialSeries> accel =
      ReadSensorText((*accel_text)->text, (*accel_text)->name, Sensor::kAccelerometer,
                     request.accel_counts ? 1 : ToSI(request.units.accel));
  if (!accel.ok()) return accel.status();
  Result<TriaxialSeries> gyro =
      ReadSensorText((*gyro_text)->text, (*gyro_text)->name, Sensor::kGyroscope,
                     request.gyro_counts ? 1 : ToSI(request.units.gyro));
  if (!gyro.ok()) return gyro.status();
  if (!accel->device_id.empty() && !gyro->device_id.empty() &&
      accel->device_id != gyro->device_id) {
    return Status::InvalidInput("the accelerometer's recording " + text::Quote(accel->source) +
                                " is from DeviceId " + accel->device_id + ", the gyroscope's " +
                                text::Quote(gyro->source) + " from " + gyro->device_id +
                                ": both must come from one IMU");
  }
  out->device_id = accel->device_id.empty() ? gyro->device_id : accel->device_id;
  MultiPositionOptions options;
  options.init_static_s = request.init_static_s;
  options.gravity_m_s2 = request.calibration.gravity_m_s2.value_or(
      NormalGravity(request.calibration.latitude_deg, request.calibration.height_m));
  options.accel_in_si = !request.accel_counts;
  options.gyro_in_si = !request.gyro_counts;
  Result<MultiPositionCalibration> cal = CalibrateMultiPosition(*accel, *gyro, options);
  if (!cal.ok()) return cal.status();
  return ToJson(*cal, request.accel_counts ? "counts" : "m/s2",
                request.gyro_counts ? "counts" : "rad/s");
}

}  // namespace

Result<ComputedCalibration> Compute(const CalibrationRequest& request) {
  ComputedCalibration out;
  const json options = OptionsJson(request);
  json identity = {{"options", options}};
  out.inputs = {{"options", options}};
  std::vector<RecordingText> texts;
  if (!request.files.empty()) {
    json files = json::array();
    std::vector<std::string> hashes;
    for (const RawFile& f : request.files) {
      texts.push_back({f.name, f.content, std::nullopt});
      files.push_back({{"name", f.name}, {"size", f.content.size()}, {"sha256", f.sha256}});
      hashes.push_back(f.sha256);
    }
    std::sort(hashes.begin(), hashes.end());  // the same files in any order are one run
    identity["files"] = hashes;
    out.inputs["files"] = files;
  }
  Result<json> document =
      request.kind == "allan"            ? ComputeAllan(request, texts, &out)
      : request.kind == "rate_table"     ? ComputeRateTable(request, texts, &out)
      : request.kind == "multi_position" ? ComputeMultiPosition(request, texts, &out)
                                         : ComputeSixPosition(request, texts, &out, &identity);
  if (!document.ok()) return document.status();
  out.document = std::move(document.value());
  out.content_sha256 = Sha256Hex(identity.dump(-1, ' ', false, json::error_handler_t::replace));
  return out;
}

}  // namespace imucal
