// The fleet at a glance (GET /v1/fleet): every device with what the device list
// shows, in one answer: its latest run, releases, drift flags, and where its
// calibration stands. What the dashboard's first page reads instead of one drift
// request per device.
#pragma once

#include <nlohmann/json.hpp>

#include "api/store.h"

namespace imucal {

// {devices [{serial, runs, latest_run {run_id, kind, recorded_at, mode} | null,
// released_runs, flags, calibration_status, due_at}], count}, by serial.
Result<nlohmann::json> ComposeFleet(Store& store, double now_unix_s);

}  // namespace imucal
