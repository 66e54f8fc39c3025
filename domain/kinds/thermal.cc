// Kind thermal: each bias's change with temperature from one still warm-up
// (core/thermal.h); the lookup's thermal part.
#include "core/thermal.h"
#include "core/xsens_reader.h"
#include "domain/kinds/kind_fields.h"
#include "domain/run_kind.h"
#include "domain/thermal_json.h"

namespace imucal {
namespace {

using nlohmann::json;
using FieldType = FieldSpec::Type;

class Thermal final : public RunKind {
 public:
  std::string_view name() const override { return "thermal"; }
  std::string_view description() const override { return "thermal"; }
  std::string_view recordings() const override {
    return "one still warm-up with a Temperature column, over 10 degC or more";
  }

  const std::vector<FieldSpec>& fields() const override {
    static const std::vector<FieldSpec> fields = {
        {.name = "order", .type = FieldType::kChoice, .choices = {"1", "2", "3", "4", "5", "auto"},
         .default_value = std::to_string(*ThermalOptions{}.order),
         .help = "of the polynomial (auto: the one of 1-5 with the smallest BIC)"},
        {.name = "reference_temperature_c", .type = FieldType::kNumber,
         .bounds = ThermalOptions::kReferenceTemperatureBounds, .unit = "degC",
         .help = "where the change is zero (default: the middle of the range)"},
        {.name = "temperature_lag_s", .type = FieldType::kNumber,
         .bounds = ThermalOptions::kTemperatureLagBounds, .unit = "s",
         .help = "the reading's lag (default: estimated from heating and cooling, else none)"},
        {.name = "bin_width_c", .type = FieldType::kNumber, .bounds = ThermalOptions::kBinWidthBounds,
         .unit = "degC", .default_value = OptionNumber(ThermalOptions{}.bin_width_c),
         .help = "the temperature bins the samples are averaged in"},
        kinds::GyroUnitField(false),
        kinds::AccelUnitField(false),
    };
    return fields;
  }

  Result<ComputedRun> Compute(const RunInputs& in) const override {
    if (in.recordings.size() != 1) {
      return Status::InvalidInput("kind thermal takes one recording (a still warm-up or "
                                  "chamber ramp); got " + std::to_string(in.recordings.size()));
    }
    ThermalOptions options;
    const std::string order = in.fields.Text("order").value_or("3");
    options.order = order == "auto" ? std::nullopt : std::optional<int>(order[0] - '0');
    options.reference_temperature_c = in.fields.Number("reference_temperature_c");
    options.temperature_lag_s = in.fields.Number("temperature_lag_s");
    options.bin_width_c = in.fields.Number("bin_width_c").value_or(options.bin_width_c);
    const InputUnits units = kinds::ReadUnits(in.fields);
    const RecordingText& text = in.recordings[0];
    Result<Recording> recording = text.ReadWith(
        [&](std::size_t size) { return XsensTextReader(text.name, units, {}, size); });
    if (!recording.ok()) return recording.status();
    Result<ThermalCalibration> fit = FitThermal(*recording, options);
    if (!fit.ok()) return fit.status();
    ComputedRun out;
    out.device_id = recording->device_id;
    out.document = ToJson(*fit);
    out.document["kind"] = name();
    out.document["mode"] = "standard";
    const auto optional = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
    out.options = {{"kind", name()},
                   {"mode", "standard"},
                   {"gyro_unit", Name(units.gyro)},
                   {"accel_unit", Name(units.accel)},
                   {"order", order},
                   {"reference_temperature_c", optional(options.reference_temperature_c)},
                   {"temperature_lag_s", optional(options.temperature_lag_s)},
                   {"bin_width_c", options.bin_width_c}};
    out.result = std::move(fit.value());
    return out;
  }

  std::optional<json> LookupPart(Part part, const json& doc) const override {
    if (part != Part::kThermal) return std::nullopt;
    return json{{"accelerometer", doc["accelerometer"]["thermal"]},
                {"gyroscope", doc["gyroscope"]["thermal"]}};
  }

  int rank(Part part) const override { return part == Part::kThermal ? 1 : 0; }
};

}  // namespace

const RunKind& ThermalKind() {
  static const Thermal kind;
  return kind;
}

}  // namespace imucal
