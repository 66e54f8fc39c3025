// Drift composition.
#include "api/drift.h"

#include <algorithm>
#include <vector>

#include "api/calibration_json.h"
#include "api/rfc3339.h"
#include "api/run_kind.h"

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

}  // namespace

Result<std::optional<json>> ComposeDrift(Store& store, const std::string& serial) {
  auto calibrating = RunsSupplying(store, serial, Part::kAccelerometer);
  if (!calibrating.ok()) return calibrating.status();
  auto noisy = RunsSupplying(store, serial, Part::kNoise);
  if (!noisy.ok()) return noisy.status();
  if (calibrating->empty() && noisy->empty()) return std::optional<json>();

  json noise = json::array();
  for (const auto& [kind, r] : *noisy) {
    json entry = *kind->LookupPart(Part::kNoise, json::parse(r.calibration_json));
    entry["run_id"] = std::to_string(r.run_id);
    entry["recorded_at"] = FormatRfc3339(r.recorded_at_unix_s);
    noise.push_back(std::move(entry));
  }
  std::vector<RunParameters> parameters;
  json ids = json::array(), skipped = json::array();
  for (const auto& [kind, r] : *calibrating) {
    std::optional<RunParameters> p = kind->DriftParameters(json::parse(r.calibration_json));
    if (!p) {
      skipped.push_back(std::to_string(r.run_id));
      continue;
    }
    p->run_id = std::to_string(r.run_id);
    p->recorded_at_unix_s = r.recorded_at_unix_s;
    parameters.push_back(std::move(*p));
    ids.push_back(std::to_string(r.run_id));
  }
  json body;
  if (parameters.size() < 2) {
    body = {{"runs", ids},
            {"differences", json::array()},
            {"repeatability", nullptr},
            {"flags", json::array()},
            {"note", "run-to-run statistics need at least two accepted runs that calibrate the "
                     "accelerometer in SI units (" + KindsSupplying(Part::kAccelerometer) + ")"}};
  } else {
    Result<RunToRun> drift = ComputeRunToRun(std::move(parameters), {});
    if (!drift.ok()) return Status::Internal(drift.status().message());
    body = ToJson(*drift);
  }
  body["device"] = serial;
  body["noise"] = noise;
  // Runs in ADC counts, which cannot be compared with the others.
  body["runs_not_compared"] = skipped;
  return std::optional<json>(std::move(body));
}

}  // namespace imucal
