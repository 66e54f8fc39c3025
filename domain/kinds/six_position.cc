// Kind six_position: the six-position static test (core/six_position.h), from six
// recordings or from six pose summaries, in standard or seed mode.
#include "core/six_position.h"
#include "domain/calibration_json.h"
#include "domain/json_text.h"
#include "domain/kinds/kind_fields.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// The accelerometer's and the gyroscope's parts of a lookup, from a calibration
// document of the six-position form (shared with multi_position).
json SensorPart(const json& sensor, const char* unit) {
  return {{"unit", sensor.value("unit", unit)},
          {"bias", sensor["bias"]},
          {"scale_factor", sensor["scale_factor"]},
          {"misalignment", sensor.value("misalignment", json(nullptr))},
          {"correction", sensor["correction"]}};
}

class SixPosition final : public RunKind {
 public:
  std::string_view name() const override { return "six_position"; }
  std::string_view description() const override { return "six-position"; }
  std::string_view recordings() const override {
    return "six static recordings, one per axis up and down (Xsens text exports or CSV, any "
           "order and names)";
  }

  bool certified() const override { return true; }

  const std::vector<FieldSpec>& fields() const override {
    static const std::vector<FieldSpec> fields = {
        {.name = "mode", .type = FieldSpec::Type::kChoice, .choices = {"standard", "seed"},
         .default_value = std::string(Name(SixPositionOptions{}.mode)),
         .help = "seed: the student report's formulas, exactly; standard: imucal's"},
        kinds::LatitudeField(),
        kinds::HeightField(),
        kinds::GravityField(),
        kinds::GyroUnitField(false),
        kinds::AccelUnitField(false),
        kinds::OutlierThresholdField(),
        // The lab's statements for the uncertainty budget (core/uncertainty.h).
        kinds::FixtureUncertaintyField(),
        {.name = "gravity_uncertainty_m_s2", .type = FieldSpec::Type::kNumber,
         .bounds = UncertaintyInputs::kGravityUncertaintyBounds, .unit = "m/s2",
         .help = "standard uncertainty of the gravity used (default: its source's)"},
        {.name = "gyro_misalignment_mrad", .type = FieldSpec::Type::kNumber,
         .bounds = UncertaintyInputs::kGyroMisalignmentBounds, .unit = "mrad",
         .default_value = OptionNumber(UncertaintyInputs{}.gyro_misalignment_mrad),
         .help = "bound of the gyroscope's misalignment, which six poses cannot estimate"},
    };
    return fields;
  }

  bool takes_summaries() const override { return true; }

  Result<ComputedRun> Compute(const RunInputs& in) const override {
    SixPositionOptions options;
    options.mode = in.fields.Text("mode") == "seed" ? Mode::kSeed : Mode::kStandard;
    kinds::Site site = kinds::ReadSite(in.fields);
    if (options.mode == Mode::kSeed && site.latitude_source == "default") {
      site.latitude_source = "seed";  // the seed's own constant, as its mode asks
    }
    options.latitude_deg = site.latitude_deg;
    options.height_m = site.height_m;
    options.gravity_m_s2 = site.gravity_m_s2;
    SummaryOptions summary;
    summary.outlier_threshold =
        in.fields.Number("outlier_threshold").value_or(summary.outlier_threshold);
    const InputUnits units = kinds::ReadUnits(in.fields);

    ComputedRun out;
    std::vector<PositionSummary> poses = in.summaries;
    if (!in.recordings.empty()) {
      Result<std::vector<PositionSummary>> read = SummarizeRecordings(in.recordings, units, summary);
      if (!read.ok()) return read.status();
      poses = std::move(read.value());
    }
    std::string product_code;
    for (const PositionSummary& p : poses) {
      if (out.device_id.empty()) out.device_id = p.device_id;
      if (product_code.empty()) product_code = p.product_code;
    }
    Result<SixPositionCalibration> cal = CalibrateSixPosition(std::move(poses), options);
    if (!cal.ok()) return cal.status();
    out.document = ToJson(*cal);
    out.document["kind"] = name();
    out.document["product_code"] = product_code.empty() ? json(nullptr) : json(product_code);
    kinds::NoteSite(site, &out.document);
    out.options = kinds::CanonicalOptions(name(), Name(options.mode), site, units,
                                          summary.outlier_threshold);
    UncertaintyInputs uncertainty;
    kinds::ReadFixtureUncertainty(in.fields, &uncertainty, &out.options);
    if (const std::optional<double> gravity = in.fields.Number("gravity_uncertainty_m_s2")) {
      uncertainty.gravity_m_s2 = *gravity;
      out.options["gravity_uncertainty_m_s2"] = *gravity;
    }
    if (const std::optional<double> bound = in.fields.Number("gyro_misalignment_mrad")) {
      uncertainty.gyro_misalignment_mrad = *bound;
      out.options["gyro_misalignment_mrad"] = *bound;
    }
    if (options.mode == Mode::kStandard) {
      Result<LabContext> lab = kinds::ReadLabContext(in, product_code);
      if (!lab.ok()) return lab.status();
      AddLabRecord(*cal, options, uncertainty, *lab, &out.document);
    }
    out.result = std::move(cal.value());
    const json& positions = out.document["positions"];
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const json& p = positions[i];
      out.positions.push_back({static_cast<int>(i), p["file"], p["orientation"],
                               p["samples"].get<std::int64_t>(), Dump(p)});
    }
    return out;
  }

  std::optional<json> LookupPart(Part part, const json& doc) const override {
    if (part == Part::kAccelerometer) return SensorPart(doc["accelerometer"], "m/s2");
    if (part != Part::kGyroscope) return std::nullopt;
    json gyro = SensorPart(doc["gyroscope"], "rad/s");
    gyro["scale_factor_observable"] = doc["gyroscope"]["scale_factor_observable"];
    return gyro;
  }

  int rank(Part part) const override { return part == Part::kNoise ? 0 : 1; }

  std::optional<RunParameters> DriftParameters(const json& doc) const override {
    Result<RunParameters> p = RunParametersFromJson(doc, "a six-position run");
    if (!p.ok()) return std::nullopt;
    return std::move(p.value());
  }
};

}  // namespace

const RunKind& SixPositionKind() {
  static const SixPosition kind;
  return kind;
}

}  // namespace imucal
