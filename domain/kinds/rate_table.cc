// Kind rate_table: gyroscope calibration from rate-table recordings named by a
// manifest (core/rate_table.h).
#include <algorithm>
#include <cmath>

#include "core/messages.h"
#include "core/rate_table.h"
#include "domain/kinds/kind_fields.h"
#include "domain/lab_record.h"
#include "domain/noise_json.h"
#include "domain/rate_table_manifest.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

class RateTable final : public RunKind {
 public:
  std::string_view name() const override { return "rate_table"; }
  std::string_view description() const override { return "rate-table"; }
  std::string_view recordings() const override {
    return "one recording per step, each named in the manifest with its axis and rate";
  }

  bool certified() const override { return true; }

  const std::vector<FieldSpec>& fields() const override {
    static const std::vector<FieldSpec> fields = {
        {.name = "manifest", .type = FieldSpec::Type::kText, .max_bytes = 1u << 20,
         .help = "JSON array of {file, axis, rate_deg_s}, one per recording"},
        kinds::LatitudeField(),
        kinds::GyroUnitField(false),
        kinds::AccelUnitField(false),
        kinds::OutlierThresholdField(),
        // The lab's statements for the uncertainty budget (core/uncertainty.h).
        kinds::FixtureUncertaintyField(),
        {.name = "reference_rate_uncertainty_ppm", .type = FieldSpec::Type::kNumber,
         .bounds = UncertaintyInputs::kReferenceRateBounds, .unit = "ppm",
         .default_value = OptionNumber(UncertaintyInputs{}.reference_rate_ppm),
         .help = "relative standard uncertainty of the table's rates"},
    };
    return fields;
  }

  Result<ComputedRun> Compute(const RunInputs& in) const override {
    const std::optional<std::string> manifest_text = in.fields.Text("manifest");
    if (!manifest_text) {
      return Status::Malformed("kind rate_table needs the field manifest: a JSON array of "
                               "{\"file\": ..., \"axis\": \"+z\", \"rate_deg_s\": 30}, one per "
                               "recording")
          .At("/manifest");
    }
    Result<std::vector<RateTableManifestEntry>> manifest =
        ParseRateTableManifest(*manifest_text, "field manifest");
    if (!manifest.ok()) return Status(manifest.status()).At("/manifest");
    // Every recording is in the manifest and every manifest entry was uploaded.
    std::vector<const RateTableManifestEntry*> entries;
    for (const RecordingText& t : in.recordings) {
      const auto it = std::find_if(manifest->begin(), manifest->end(),
                                   [&](const RateTableManifestEntry& e) { return e.file == t.name; });
      if (it == manifest->end()) {
        return Status::InvalidInput("recording " + text::Quote(t.name) +
                                    " is not in the manifest: give its axis and rate");
      }
      entries.push_back(&*it);
    }
    for (const RateTableManifestEntry& e : *manifest) {
      if (std::none_of(in.recordings.begin(), in.recordings.end(),
                       [&](const RecordingText& t) { return t.name == e.file; })) {
        return Status::InvalidInput("the manifest names " + text::Quote(e.file) +
                                    ", which was not uploaded");
      }
    }
    const InputUnits units = kinds::ReadUnits(in.fields);
    SummaryOptions summary;
    summary.outlier_threshold =
        in.fields.Number("outlier_threshold").value_or(summary.outlier_threshold);
    Result<std::vector<PositionSummary>> summaries =
        SummarizeRecordings(in.recordings, units, RateStepSummaryOptions(summary));
    if (!summaries.ok()) return summaries.status();
    ComputedRun out;
    std::vector<RateStep> steps;
    std::string product_code;
    for (std::size_t i = 0; i < in.recordings.size(); ++i) {
      if (out.device_id.empty()) out.device_id = (*summaries)[i].device_id;
      if (product_code.empty()) product_code = (*summaries)[i].product_code;
      steps.push_back({(*summaries)[i], entries[i]->axis, entries[i]->rate_deg_s * kRadPerDeg});
    }
    const kinds::Site site = kinds::ReadSite(in.fields);
    RateTableOptions options;
    options.latitude_deg = site.latitude_deg;
    Result<RateTableCalibration> cal = CalibrateRateTable(steps, options);
    if (!cal.ok()) return cal.status();
    out.document = ToJson(*cal, options.latitude_deg);
    out.document["kind"] = name();
    out.document["mode"] = "standard";
    out.document["product_code"] = product_code.empty() ? json(nullptr) : json(product_code);
    out.document["device_id"] = out.device_id.empty() ? json(nullptr) : json(out.device_id);
    kinds::NoteSite(site, &out.document);
    out.options = kinds::CanonicalOptions(name(), "standard", site, units, summary.outlier_threshold);
    UncertaintyInputs uncertainty;
    kinds::ReadFixtureUncertainty(in.fields, &uncertainty, &out.options);
    if (const std::optional<double> ppm = in.fields.Number("reference_rate_uncertainty_ppm")) {
      uncertainty.reference_rate_ppm = *ppm;
      out.options["reference_rate_uncertainty_ppm"] = *ppm;
    }
    Result<LabContext> lab = kinds::ReadLabContext(in, product_code);
    if (!lab.ok()) return lab.status();
    AddLabRecord(steps, options, *cal, uncertainty, *lab, &out.document);
    json listed = json::array();
    for (const RateTableManifestEntry& e : *manifest) {
      listed.push_back({{"file", e.file}, {"axis", Name(e.axis)}, {"rate_deg_s", e.rate_deg_s}});
    }
    out.options["manifest"] = listed;
    out.result = std::move(cal.value());
    return out;
  }

  std::optional<json> LookupPart(Part part, const json& doc) const override {
    if (part != Part::kGyroscope || !doc["gyroscope"].is_object()) return std::nullopt;
    const json& g = doc["gyroscope"];
    return json{{"unit", g.value("unit", "rad/s")},
                {"bias", g["bias"]},
                {"scale_factor", g["scale_factor"]},
                {"scale_factor_observable", true},
                {"misalignment", g.value("misalignment", json(nullptr))},
                {"correction", g["correction"]}};
  }

  // A rate table observes the gyroscope's scale factor against reference rates.
  int rank(Part part) const override { return part == Part::kGyroscope ? 3 : 0; }
};

}  // namespace

const RunKind& RateTableKind() {
  static const RateTable kind;
  return kind;
}

}  // namespace imucal
