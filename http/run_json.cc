// Runs and devices to JSON.
#include "http/run_json.h"

#include "domain/certificate.h"
#include "domain/rfc3339.h"
#include "domain/run_kind.h"

namespace imucal {

using nlohmann::json;

json RunJson(const StoredRun& run, bool with_positions) {
  json j = json::parse(run.calibration_json);
  if (!with_positions) j.erase("positions");
  j["run_id"] = std::to_string(run.run_id);
  j["device"] = run.device;
  j["kind"] = run.kind;
  j["recorded_at"] = FormatRfc3339(run.recorded_at_unix_s);
  j["uploaded_at"] = FormatRfc3339(run.uploaded_at_unix_s);
  j["status"] = run.accepted ? "accepted" : "rejected";
  j["reject_reason"] = run.reject_reason ? json(*run.reject_reason) : json(nullptr);
  j["released"] = run.released;
  j["certificate"] =
      run.certificate ? json{{"number", CertificateNumber(run.certificate->number)},
                             {"issued_at", FormatRfc3339(run.certificate->issued_at_unix_s)},
                             {"released_by", run.certificate->released_by}}
                      : json(nullptr);
  j["content_sha256"] = run.content_sha256;
  j["operator"] = run.operator_name;
  j["rig"] = run.rig;
  j["notes"] = run.notes;
  j["inputs"] = json::parse(run.inputs_json);
  return j;
}

json DeviceJson(const DeviceRecord& d) {
  json released = json::object();
  for (const auto& [kind, run_id] : d.released_runs) released[kind] = std::to_string(run_id);
  return {{"serial", d.serial},
          {"created_at", FormatRfc3339(d.created_at_unix_s)},
          {"runs", d.runs},
          {"released_run_id", released.value(SixPositionKind().name(), json(nullptr))},
          {"released_runs", released},
          {"latest_run", d.latest ? RunJson(*d.latest, false) : json(nullptr)}};
}

std::string RunPath(const StoredRun& run) {
  return "/v1/devices/" + run.device + "/runs/" + std::to_string(run.run_id);
}

}  // namespace imucal
