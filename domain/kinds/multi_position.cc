// Kind multi_position: both sensors' calibration from one continuous recording
// held still in many orientations (core/multi_position.h; Tedaldi et al. 2014).
#include "core/earth.h"
#include "core/messages.h"
#include "core/multi_position.h"
#include "core/sensor_series.h"
#include "domain/calibration_json.h"
#include "domain/kinds/kind_fields.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// The recording called `name`, or the only one when `name` is empty.
Result<const RecordingText*> Named(const std::vector<RecordingText>& texts,
                                   const std::optional<std::string>& name, const char* field,
                                   const char* sensor) {
  if (!name) {
    if (texts.size() == 1) return &texts[0];
    return Status::Malformed("kind multi_position with " + std::to_string(texts.size()) +
                             " recordings: name the " + sensor + "'s with the field " + field)
        .At(PointerToken(field));
  }
  for (const RecordingText& t : texts) {
    if (t.name == *name) return &t;
  }
  return Status::InvalidInput(std::string("field ") + field + ": no recording called " +
                              text::Quote(*name) + " was uploaded")
      .At(PointerToken(field));
}

class MultiPosition final : public RunKind {
 public:
  std::string_view name() const override { return "multi_position"; }
  std::string_view description() const override { return "multi-position"; }
  std::string_view recordings() const override {
    return "one continuous recording with both sensors, or two ('t x y z' files, Xsens exports or "
           "CSV), starting init_static_s still";
  }

  const std::vector<FieldSpec>& fields() const override {
    static const std::vector<FieldSpec> fields = {
        {.name = "accel_file", .type = FieldSpec::Type::kText,
         .help = "the recording with the accelerometer (needed with two recordings)"},
        {.name = "gyro_file", .type = FieldSpec::Type::kText,
         .help = "the recording with the gyroscope (needed with two recordings)"},
        {.name = "init_static_s", .type = FieldSpec::Type::kNumber,
         .bounds = MultiPositionOptions::kInitStaticBounds, .unit = "s",
         .default_value = OptionNumber(MultiPositionOptions{}.init_static_s),
         .help = "the still period the recording starts with"},
        kinds::AccelUnitField(true),
        kinds::GyroUnitField(true),
        kinds::LatitudeField(),
        kinds::HeightField(),
        kinds::GravityField(),
    };
    return fields;
  }

  bool has_xsens_recordings() const override { return false; }

  Result<ComputedRun> Compute(const RunInputs& in) const override {
    const std::vector<RecordingText>& texts = in.recordings;
    if (texts.empty() || texts.size() > 2) {
      return Status::InvalidInput("kind multi_position takes one recording with both sensors or "
                                  "two (accel_file, gyro_file); got " +
                                  std::to_string(texts.size()));
    }
    Result<const RecordingText*> accel_text =
        Named(texts, in.fields.Text("accel_file"), "accel_file", "accelerometer");
    if (!accel_text.ok()) return accel_text.status();
    Result<const RecordingText*> gyro_text =
        Named(texts, in.fields.Text("gyro_file"), "gyro_file", "gyroscope");
    if (!gyro_text.ok()) return gyro_text.status();
    const bool accel_counts = in.fields.Text("accel_unit") == "counts";
    const bool gyro_counts = in.fields.Text("gyro_unit") == "counts";
    const InputUnits units = kinds::ReadUnits(in.fields);
    const auto read = [](const RecordingText& text, Sensor sensor, double to_si) {
      return text.ReadWith([&](std::size_t size) {
        return SensorTextReader(text.name, sensor, to_si, size);
      });
    };
    Result<TriaxialSeries> accel =
        read(**accel_text, Sensor::kAccelerometer, accel_counts ? 1 : ToSI(units.accel));
    if (!accel.ok()) return accel.status();
    Result<TriaxialSeries> gyro =
        read(**gyro_text, Sensor::kGyroscope, gyro_counts ? 1 : ToSI(units.gyro));
    if (!gyro.ok()) return gyro.status();
    if (!accel->device_id.empty() && !gyro->device_id.empty() &&
        accel->device_id != gyro->device_id) {
      return Status::InvalidInput("the accelerometer's recording " + text::Quote(accel->source) +
                                  " is from DeviceId " + accel->device_id + ", the gyroscope's " +
                                  text::Quote(gyro->source) + " from " + gyro->device_id +
                                  ": both must come from one IMU");
    }
    const kinds::Site site = kinds::ReadSite(in.fields);
    MultiPositionOptions options;
    options.init_static_s = in.fields.Number("init_static_s").value_or(options.init_static_s);
    options.gravity_m_s2 = site.gravity_m_s2.value_or(NormalGravity(site.latitude_deg, site.height_m));
    options.accel_in_si = !accel_counts;
    options.gyro_in_si = !gyro_counts;
    Result<MultiPositionCalibration> cal = CalibrateMultiPosition(*accel, *gyro, options);
    if (!cal.ok()) return cal.status();
    ComputedRun out;
    out.device_id = accel->device_id.empty() ? gyro->device_id : accel->device_id;
    out.document = ToJson(*cal);
    out.document["kind"] = name();
    if (!site.gravity_m_s2) kinds::NoteSite(site, &out.document);
    const std::optional<double> temperature =
        accel->mean_temperature_c ? accel->mean_temperature_c : gyro->mean_temperature_c;
    out.document["temperature_c"] = temperature ? json(*temperature) : json(nullptr);
    out.options = kinds::CanonicalOptions(name(), "standard", site, units, 2.5);
    if (accel_counts) out.options["accel_unit"] = "counts";
    if (gyro_counts) out.options["gyro_unit"] = "counts";
    out.options["accel_file"] = in.fields.Text("accel_file").value_or("");
    out.options["gyro_file"] = in.fields.Text("gyro_file").value_or("");
    out.options["init_static_s"] = options.init_static_s;
    out.result = std::move(cal.value());
    return out;
  }

  std::optional<json> LookupPart(Part part, const json& doc) const override {
    const char* sensor = part == Part::kAccelerometer ? "accelerometer"
                         : part == Part::kGyroscope   ? "gyroscope"
                                                      : nullptr;
    if (sensor == nullptr) return std::nullopt;
    const json& s = doc[sensor];
    json out = {{"unit", s["unit"]},
                {"bias", s["bias"]},
                {"scale_factor", s["scale_factor"]},
                {"misalignment", s["misalignment"]},
                {"correction", s["correction"]}};
    if (part == Part::kGyroscope) out["scale_factor_observable"] = true;
    return out;
  }

  // Its gyroscope's scale factor is observed (from the rotations between poses):
  // above a six-position run's, below a rate table's.
  int rank(Part part) const override {
    return part == Part::kGyroscope ? 2 : part == Part::kAccelerometer ? 1 : 0;
  }

  std::optional<RunParameters> DriftParameters(const json& doc) const override {
    if (doc["accelerometer"].value("unit", "") != "m/s2" ||
        doc["gyroscope"].value("unit", "") != "rad/s") {
      return std::nullopt;  // ADC counts: not comparable with SI runs
    }
    Result<RunParameters> p = RunParametersFromJson(doc, "a multi-position run");
    if (!p.ok()) return std::nullopt;
    return std::move(p.value());
  }
};

}  // namespace

const RunKind& MultiPositionKind() {
  static const MultiPosition kind;
  return kind;
}

}  // namespace imucal
