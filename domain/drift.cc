// Drift composition.
#include "domain/drift.h"

#include <algorithm>
#include <vector>

#include "core/temperature_trend.h"
#include "domain/calibration_json.h"
#include "domain/eigen_json.h"
#include "domain/json_text.h"
#include "domain/rfc3339.h"
#include "domain/run_digest.h"
#include "domain/run_kind.h"
#include "domain/thermal_json.h"

namespace imucal {
namespace {

using nlohmann::json;

// The accepted runs of the kinds that supply `part`, oldest first.
Result<std::vector<std::pair<const RunKind*, StoredRun>>> RunsSupplying(Store& store,
                                                                         const std::string& serial,
                                                                         Part part) {
  std::vector<std::pair<const RunKind*, StoredRun>> runs;
  for (const RunKind* kind : RunKinds()) {
    if (kind->rank(part) == 0) continue;
    Result<std::vector<StoredRun>> accepted = store.AcceptedRuns(serial, std::string(kind->name()));
    if (!accepted.ok()) return accepted.status();
    for (StoredRun& r : *accepted) runs.emplace_back(kind, std::move(r));
  }
  std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    return std::tie(a.second.recorded_at_unix_s, a.second.run_id) <
           std::tie(b.second.recorded_at_unix_s, b.second.run_id);
  });
  return runs;
}

// The compared parameters of the runs that supply the accelerometer (kinds
// with DriftParameters), and the ids of those that cannot be compared (ADC counts).
struct Compared {
  std::size_t runs = 0;                   // that supply the accelerometer
  std::vector<RunParameters> parameters;  // oldest first
  std::vector<std::string_view> kinds;    // of each run in parameters
  json ids = json::array(), skipped = json::array();
};
Result<Compared> CompareRuns(Store& store, const std::string& serial) {
  auto calibrating = RunsSupplying(store, serial, Part::kAccelerometer);
  if (!calibrating.ok()) return calibrating.status();
  Compared c;
  c.runs = calibrating->size();
  for (const auto& [kind, r] : *calibrating) {
    std::optional<RunParameters> p = DigestOf(r).drift;
    if (!p) {
      c.skipped.push_back(std::to_string(r.run_id));
      continue;
    }
    p->run_id = std::to_string(r.run_id);
    p->recorded_at_unix_s = r.recorded_at_unix_s;
    c.parameters.push_back(std::move(*p));
    c.kinds.push_back(kind->name());
    c.ids.push_back(std::to_string(r.run_id));
  }
  return c;
}

json LineJson(const TemperatureLine& l) {
  return {{"at_mean_temperature", json_of::Vec(l.at_mean_temperature)},
          {"slope_per_c", json_of::Vec(l.slope_per_c)},
          {"slope_std_error", json_of::Vec(l.slope_std_error)},
          {"explained_fraction", json_of::Vec(l.explained_fraction)}};
}

// {trend, thermal_model, notes}: the straight lines across the runs and what the
// current thermal run's models explain, each null with a note when not available.
Result<json> TemperatureJson(Store& store, const std::string& serial,
                             const std::vector<RunParameters>& parameters) {
  json out = {{"trend", nullptr}, {"thermal_model", nullptr}, {"notes", json::array()}};
  Result<TemperatureTrend> trend = FitTemperatureTrend(parameters);
  if (trend.ok()) {
    out["trend"] = {{"runs", trend->runs},
                    {"mean_temperature_c", trend->mean_temperature_c},
                    {"temperature_range_c", {trend->temperature_range_c[0], trend->temperature_range_c[1]}},
                    {"accelerometer", {{"bias", LineJson(trend->accel_bias)},
                                       {"scale_factor", LineJson(trend->accel_scale_factor)}}},
                    {"gyroscope", {{"bias", LineJson(trend->gyro_bias)}}}};
  } else {
    out["notes"].push_back("trend: " + trend.status().message());
  }
  Result<std::optional<StoredRun>> thermal = store.CurrentRun(serial, std::string(ThermalKind().name()));
  if (!thermal.ok()) return thermal.status();
  if (!*thermal) {
    out["notes"].push_back("thermal_model: the device has no accepted thermal run");
    return out;
  }
  const json doc = json::parse((*thermal)->calibration_json, nullptr, false);
  const auto model_of = [&doc](const char* sensor) {
    return doc.is_object() && doc.contains(sensor) && doc[sensor].is_object() && doc[sensor].contains("thermal")
               ? doc[sensor]["thermal"]
               : json();
  };
  Result<ThermalModel> accel = ThermalModelFromJson(model_of("accelerometer"));
  Result<ThermalModel> gyro = ThermalModelFromJson(model_of("gyroscope"));
  if (!accel.ok() || !gyro.ok()) {
    return Status::Internal("thermal run " + std::to_string((*thermal)->run_id) + " has no readable model");
  }
  json model = {{"run_id", std::to_string((*thermal)->run_id)},
                {"accelerometer", model_of("accelerometer")},
                {"gyroscope", model_of("gyroscope")},
                {"explains", nullptr}};
  Result<ExplainedSpread> spread = ExplainSpread(parameters, *accel, *gyro);
  if (spread.ok()) {
    model["explains"] = {{"runs", spread->runs},
                         {"accel_bias_fraction", json_of::Vec(spread->accel_bias_fraction)},
                         {"gyro_bias_fraction", json_of::Vec(spread->gyro_bias_fraction)},
                         {"accel_bias_std_after_m_s2", json_of::Vec(spread->accel_bias_std_after)},
                         {"gyro_bias_std_after_rad_s", json_of::Vec(spread->gyro_bias_std_after)}};
  } else {
    out["notes"].push_back("thermal_model.explains: " + spread.status().message());
  }
  out["thermal_model"] = std::move(model);
  return out;
}

}  // namespace

Result<std::optional<json>> ComposeThermal(Store& store, const std::string& serial) {
  Result<Compared> compared = CompareRuns(store, serial);
  if (!compared.ok()) return compared.status();
  if (compared->runs == 0) return std::optional<json>();
  json runs = json::array();
  std::size_t without = 0;
  for (std::size_t i = 0; i < compared->parameters.size(); ++i) {
    const RunParameters& p = compared->parameters[i];
    if (!p.temperature_c) {
      ++without;
      continue;
    }
    runs.push_back({{"run_id", p.run_id},
                    {"kind", compared->kinds[i]},
                    {"recorded_at", FormatRfc3339(*p.recorded_at_unix_s)},
                    {"temperature_c", *p.temperature_c},
                    {"accelerometer", {{"bias", json_of::Vec(p.accel_bias)},
                                       {"scale_factor", json_of::Vec(p.accel_scale_factor)}}},
                    {"gyroscope", {{"bias", json_of::Vec(p.gyro_bias)}}}});
  }
  Result<json> temperature = TemperatureJson(store, serial, compared->parameters);
  if (!temperature.ok()) return temperature.status();
  json body = std::move(temperature.value());
  body["device"] = serial;
  body["runs"] = std::move(runs);
  body["runs_without_temperature"] = without + compared->skipped.size();
  return std::optional<json>(std::move(body));
}

Result<std::size_t> CountDriftFlags(Store& store, const std::string& serial) {
  Result<Compared> compared = CompareRuns(store, serial);
  if (!compared.ok()) return compared.status();
  if (compared->parameters.size() < 2) return std::size_t{0};
  Result<RunToRun> drift = ComputeRunToRun(compared->parameters, {});
  if (!drift.ok()) return Status::Internal(drift.status().message());
  return drift->flags.size();
}

Result<std::optional<json>> ComposeDrift(Store& store, const std::string& serial) {
  Result<Compared> compared = CompareRuns(store, serial);
  if (!compared.ok()) return compared.status();
  auto noisy = RunsSupplying(store, serial, Part::kNoise);
  if (!noisy.ok()) return noisy.status();
  if (compared->runs == 0 && noisy->empty()) return std::optional<json>();

  json noise = json::array();
  for (const auto& [kind, r] : *noisy) {
    json entry = *kind->LookupPart(Part::kNoise, json::parse(r.calibration_json));
    entry["run_id"] = std::to_string(r.run_id);
    entry["recorded_at"] = FormatRfc3339(r.recorded_at_unix_s);
    noise.push_back(std::move(entry));
  }
  Result<json> temperature = TemperatureJson(store, serial, compared->parameters);
  if (!temperature.ok()) return temperature.status();
  json body;
  if (compared->parameters.size() < 2) {
    body = {{"runs", compared->ids},
            {"differences", json::array()},
            {"repeatability", nullptr},
            {"flags", json::array()},
            {"note", "run-to-run statistics need at least two accepted runs that calibrate the "
                     "accelerometer in SI units (" + KindsSupplying(Part::kAccelerometer) + ")"}};
  } else {
    Result<RunToRun> drift = ComputeRunToRun(compared->parameters, {});
    if (!drift.ok()) return Status::Internal(drift.status().message());
    body = ToJson(*drift);
  }
  body["device"] = serial;
  body["noise"] = noise;
  // Runs in ADC counts, which cannot be compared with the others.
  body["runs_not_compared"] = compared->skipped;
  body["temperature"] = std::move(temperature.value());
  return std::optional<json>(std::move(body));
}

}  // namespace imucal
