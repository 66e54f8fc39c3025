// Reading uploads in both forms, and computing them.
#include "http/upload_form.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/messages.h"
#include "domain/json_text.h"
#include "http/keys.h"

namespace imucal {
namespace {

using nlohmann::json;

// The kind a request names (six_position when it names none).
Result<const RunKind*> KindOf(const json* value) {
  if (value == nullptr || value->is_null()) return &SixPositionKind();
  if (!value->is_string()) return Status::Malformed("field kind must be a string").At("/kind");
  const RunKind* kind = FindKind(value->get<std::string>());
  if (kind == nullptr) {
    return Status::Malformed("field kind: " + text::Quote(value->get<std::string>()) +
                             " is not one of " + KindNames())
        .At("/kind");
  }
  return kind;
}

Result<Eigen::Vector3d> PoseVector(const json& pose, const char* field, const std::string& where,
                                   const std::string& pointer) {
  if (!pose.contains(field)) {
    return Status::Malformed("field " + where + "." + field + " is missing").At(pointer + "/" + field);
  }
  const json& v = pose[field];
  if (!v.is_array() || v.size() != 3 ||
      !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); })) {
    return Status::Malformed("field " + where + "." + field + " must be an array of 3 numbers")
        .At(pointer + "/" + field);
  }
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

// One pose summary: accel_mean, gyro_mean, optional accel_std, gyro_std, samples,
// orientation and file; bounded as a recording's summary is (CheckSummary).
Result<PositionSummary> ReadPose(const json& pose, std::size_t index) {
  const std::string where = "positions[" + std::to_string(index) + "]";
  const std::string pointer = "/positions/" + std::to_string(index);
  if (!pose.is_object()) return Status::Malformed("field " + where + " must be an object").At(pointer);
  for (const auto& [key, value] : pose.items()) {
    static const std::vector<std::string> kKnown = {"file",     "orientation", "samples",
                                                    "accel_mean", "gyro_mean", "accel_std",
                                                    "gyro_std", "temperature_c"};
    if (std::find(kKnown.begin(), kKnown.end(), key) == kKnown.end()) {
      return Status::Malformed("field " + where + "." + key + " is not one a pose summary has "
                               "(file, orientation, samples, accel_mean, gyro_mean, accel_std, "
                               "gyro_std, temperature_c)")
          .At(pointer + PointerToken(key));
    }
  }
  PositionSummary p;
  p.file = where;
  if (pose.contains("file")) {
    if (!pose["file"].is_string() || pose["file"].get<std::string>().size() > 256) {
      return Status::Malformed("field " + where + ".file must be a name of at most 256 bytes")
          .At(pointer + "/file");
    }
    p.file = pose["file"].get<std::string>();
  }
  if (pose.contains("orientation")) {
    const json& o = pose["orientation"];
    p.label = o.is_string() ? ParseOrientation(o.get<std::string>()) : std::nullopt;
    if (!p.label) {
      return Status::Malformed("field " + where + ".orientation must be one of +x -x +y -y +z -z")
          .At(pointer + "/orientation");
    }
  }
  std::optional<std::size_t> samples;
  if (pose.contains("samples")) {
    const json& n = pose["samples"];
    if (!n.is_number_integer() || n.get<long long>() < 2 || n.get<long long>() > 1000000000000LL) {
      return Status::InvalidInput("field " + where + ".samples must be a whole number from 2 "
                                  "to 10^12")
          .At(pointer + "/samples");
    }
    samples = n.get<std::size_t>();
    p.rows = *samples;
  }
  if (pose.contains("temperature_c")) {
    if (!pose["temperature_c"].is_number()) {
      return Status::Malformed("field " + where + ".temperature_c must be a number (°C)")
          .At(pointer + "/temperature_c");
    }
    p.temperature_c = pose["temperature_c"].get<double>();
  }
  for (int sensor = 0; sensor < 2; ++sensor) {
    Result<Eigen::Vector3d> mean = PoseVector(pose, sensor ? "gyro_mean" : "accel_mean", where, pointer);
    if (!mean.ok()) return mean.status();
    std::optional<Eigen::Vector3d> std_dev;
    const char* std_field = sensor ? "gyro_std" : "accel_std";
    if (pose.contains(std_field)) {
      Result<Eigen::Vector3d> s = PoseVector(pose, std_field, where, pointer);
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
  if (Status s = CheckSummary(p, SummaryOptions{}); !s.ok()) return s;
  return p;
}

// What of the summaries the result depends on, for the content hash.
json SummaryIdentity(const std::vector<PositionSummary>& summaries) {
  json poses = json::array();
  for (const PositionSummary& p : summaries) {
    const auto se = [&](int c) { return p.channels[c].std_error.value_or(-1); };
    poses.push_back({{"accel_mean", {p.channels[0].mean, p.channels[1].mean, p.channels[2].mean}},
                     {"gyro_mean", {p.channels[3].mean, p.channels[4].mean, p.channels[5].mean}},
                     {"accel_std_error", {se(0), se(1), se(2)}},
                     {"gyro_std_error", {se(3), se(4), se(5)}}});
    if (p.temperature_c) poses.back()["temperature_c"] = *p.temperature_c;
  }
  return poses;
}

}  // namespace

Result<UploadRequest> ReadMultipartUpload(const std::vector<FormPart>& parts) {
  UploadRequest r;
  std::map<std::string, json> fields;
  for (const FormPart& part : parts) {
    if (!part.filename.empty()) {
      for (const RawFile& f : r.files) {
        if (f.name == part.filename) return TwoRecordingsNamed(part.filename);
      }
      r.files.push_back({std::string(part.filename), part.content, Sha256Hex(part.content)});
      continue;
    }
    if (!fields.emplace(std::string(part.name), std::string(part.content)).second) {
      return Status::Malformed("field " + std::string(part.name) + " is given twice")
          .At(PointerToken(part.name));
    }
  }
  const auto kind = fields.find("kind");
  Result<const RunKind*> k = KindOf(kind == fields.end() ? nullptr : &kind->second);
  if (!k.ok()) return k.status();
  r.kind = *k;
  Result<RunFields> read = RunFields::Read(fields, true, r.kind->name(), r.kind->fields());
  if (!read.ok()) return read.status();
  r.fields = std::move(read.value());
  if (r.files.empty()) {
    return Status::Malformed("no recordings: send one part with a filename per recording "
                             "(curl -F 'a=@pose1.txt' ...)");
  }
  return r;
}

Result<UploadRequest> ReadJsonUpload(std::string_view body) {
  const json doc = json::parse(body, nullptr, false);
  if (doc.is_discarded()) return Status::Malformed("the body is not valid JSON");
  if (!doc.is_object()) return Status::Malformed("the body must be a JSON object");
  UploadRequest r;
  Result<const RunKind*> k = KindOf(doc.contains("kind") ? &doc["kind"] : nullptr);
  if (!k.ok()) return k.status();
  r.kind = *k;
  if (!r.kind->takes_summaries()) {
    return Status::Malformed("kind " + std::string(r.kind->name()) + " needs its recordings: "
                             "send them as multipart/form-data parts with filenames");
  }
  std::map<std::string, json> fields;
  for (const auto& [key, value] : doc.items()) {
    if (key != "positions") fields.emplace(key, value);
  }
  Result<RunFields> read = RunFields::Read(fields, false, r.kind->name(), r.kind->fields());
  if (!read.ok()) return read.status();
  r.fields = std::move(read.value());
  if (!doc.contains("positions") || !doc["positions"].is_array() || doc["positions"].empty() ||
      doc["positions"].size() > 64) {
    return Status::Malformed("field positions must be an array of 1 to 64 pose summaries "
                             "({accel_mean, gyro_mean, accel_std?, gyro_std?, samples?, temperature_c?})")
        .At("/positions");
  }
  for (std::size_t i = 0; i < doc["positions"].size(); ++i) {
    Result<PositionSummary> p = ReadPose(doc["positions"][i], i);
    if (!p.ok()) return p.status();
    r.summaries.push_back(std::move(p.value()));
  }
  r.summary_identity = SummaryIdentity(r.summaries);
  return r;
}

Result<ComputedUpload> ComputeUpload(const UploadRequest& request, const LabContextSource& lab) {
  RunInputs inputs{request.fields, {}, request.summaries, lab};
  for (const RawFile& f : request.files) inputs.recordings.push_back({f.name, f.content, std::nullopt});
  Result<ComputedRun> run = request.kind->Compute(inputs);
  if (!run.ok()) return run.status();
  ComputedUpload out{std::move(run.value()), {}, {}};
  json identity = {{"options", out.run.options}};
  out.inputs = {{"options", out.run.options}};
  if (!request.files.empty()) {
    json files = json::array();
    std::vector<std::string> hashes;
    for (const RawFile& f : request.files) {
      files.push_back({{"name", f.name}, {"size", f.content.size()}, {"sha256", f.sha256}});
      hashes.push_back(f.sha256);
    }
    std::sort(hashes.begin(), hashes.end());  // the same files in any order are one run
    identity["files"] = hashes;
    out.inputs["files"] = files;
  } else {
    identity["positions"] = request.summary_identity;
    out.inputs["positions"] = request.summaries.size();
  }
  out.content_sha256 = Sha256Hex(Dump(identity));
  return out;
}

}  // namespace imucal
