// Kind allan: the Allan deviation and IEEE 952 noise terms of one long static
// recording (core/allan.h).
#include "core/allan.h"
#include "core/triaxial_reader.h"
#include "core/xsens_reader.h"
#include "domain/exports.h"
#include "domain/kinds/kind_fields.h"
#include "domain/lab_record.h"
#include "domain/noise_json.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// One sensor's "t x y z" recording as a recording whose other sensor is missing.
Result<Recording> ReadTriaxial(const RecordingText& text, bool gyro, const InputUnits& units) {
  const double to_si = gyro ? ToSI(units.gyro) : ToSI(units.accel);
  Result<TriaxialSeries> series = text.ReadWith(
      [&](std::size_t size) { return TriaxialTextReader(text.name, to_si, size); });
  if (!series.ok()) return series.status();
  Recording r;
  r.source = text.name;
  r.time_s = std::move(series->time_s);
  for (int c = 0; c < kChannelCount; ++c) {
    const bool here = (c >= 3) == gyro;
    r.channels[c] = here ? std::move(series->axes[c % 3])
                         : std::vector<double>(r.time_s.size(), std::nan(""));
  }
  return r;
}

class Allan final : public RunKind {
 public:
  std::string_view name() const override { return "allan"; }
  std::string_view description() const override { return "Allan-deviation"; }
  std::string_view recordings() const override {
    return "one long static recording (an Xsens export or CSV; with triaxial, a 't x y z' file)";
  }

  const std::vector<FieldSpec>& fields() const override {
    static const std::vector<FieldSpec> fields = {
        {.name = "rate_hz", .type = FieldSpec::Type::kNumber, .bounds = kSampleRateBounds,
         .unit = "Hz", .help = "the sample rate (default: the header's, else the time column's)"},
        kinds::GyroUnitField(false),
        kinds::AccelUnitField(false),
        {.name = "triaxial", .type = FieldSpec::Type::kChoice, .choices = {"accel", "gyro"},
         .help = "the recording is this one sensor's 't x y z' file, not an Xsens export"},
    };
    return fields;
  }

  Result<ComputedRun> Compute(const RunInputs& in) const override {
    if (in.recordings.size() != 1) {
      return Status::InvalidInput("kind allan takes one recording (a long static one); got " +
                                  std::to_string(in.recordings.size()));
    }
    const InputUnits units = kinds::ReadUnits(in.fields);
    const RecordingText& text = in.recordings[0];
    const std::optional<double> rate_hz = in.fields.Number("rate_hz");
    const std::optional<std::string> triaxial = in.fields.Text("triaxial");
    // The times are read only to find the rate where neither rate_hz nor the
    // header gives it.
    const ReadColumns columns = {
        .time = rate_hz ? ReadColumns::Time::kSkip : ReadColumns::Time::kWithoutRate,
        .temperature = false};
    Result<Recording> recording =
        triaxial ? ReadTriaxial(text, *triaxial == "gyro", units)
                 : text.ReadWith([&](std::size_t size) {
                     return XsensTextReader(text.name, units, columns, size);
                   });
    if (!recording.ok()) return recording.status();
    Result<double> tau0 = rate_hz ? Result<double>(1 / *rate_hz) : SampleInterval(*recording);
    if (!tau0.ok()) return tau0.status().WithContext("field rate_hz is missing").At("/rate_hz");
    const std::string product_code = recording->product_code;
    ComputedRun out;
    out.device_id = recording->device_id;
    Result<RecordingAllan> allan = AnalyzeRecordingAllan(std::move(recording.value()), *tau0);
    if (!allan.ok()) return allan.status();
    out.document = ToJson(*allan);
    out.document["kind"] = name();
    out.document["mode"] = "standard";
    // The site and threshold do not enter an Allan analysis; they are kept in the
    // options for the content hash's sake (its form is older than kinds as modules).
    out.options = kinds::CanonicalOptions(name(), "standard", kinds::ReadSite(in.fields), units, 2.5);
    out.options["rate_hz"] = rate_hz ? json(*rate_hz) : json(nullptr);
    if (triaxial) out.options["triaxial"] = *triaxial;
    out.document["product_code"] = product_code.empty() ? json(nullptr) : json(product_code);
    Result<LabContext> lab = kinds::ReadLabContext(in, product_code);
    if (!lab.ok()) return lab.status();
    AddNoiseConformity(*allan, *lab, &out.document);
    out.result = std::move(allan.value());
    return out;
  }

  std::optional<json> LookupPart(Part part, const json& doc) const override {
    if (part != Part::kNoise) return std::nullopt;
    return NoiseSummary(doc);
  }

  int rank(Part part) const override { return part == Part::kNoise ? 1 : 0; }
};

}  // namespace

const RunKind& AllanKind() {
  static const Allan kind;
  return kind;
}

}  // namespace imucal
