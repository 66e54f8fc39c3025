// Stored runs and devices as the API serves them (the Run and Device schemas of
// http/openapi.json).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "domain/store.h"

namespace imucal {

// The run's calibration document with run_id, device, kind, recorded_at,
// uploaded_at, status, reject_reason, released, content_sha256, operator, rig,
// notes and inputs; without its positions in lists (with_positions false).
nlohmann::json RunJson(const StoredRun& run, bool with_positions);

// serial, created_at, runs, released_run_id (the six-position run's),
// released_runs (by kind), latest_run (without positions).
nlohmann::json DeviceJson(const DeviceRecord& device);

// "/v1/devices/SERIAL/runs/ID".
std::string RunPath(const StoredRun& run);

}  // namespace imucal
