// A device's run-to-run drift (GET /v1/devices/{serial}/drift): the seed's
// differences between consecutive runs and the repeatability statistics, over the
// accepted runs of the kinds that supply the lookup's accelerometer (so that the
// drift follows the runs a device is served from), and the noise terms of the
// kinds that supply its noise, oldest first.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "domain/store.h"

namespace imucal {

// nullopt when the device has no accepted run of those kinds. Its temperature
// member says how much of the runs' spread temperature explains (see
// ComposeThermal).
Result<std::optional<nlohmann::json>> ComposeDrift(Store& store, const std::string& serial);

// How many flags ComposeDrift's document would hold, without the rest of it (the
// noise terms, the temperature): what the fleet's list shows of each device.
Result<std::size_t> CountDriftFlags(Store& store, const std::string& serial);

// The device's parameters against temperature (GET /v1/devices/{serial}/thermal):
// {device, runs [{run_id, kind, recorded_at, temperature_c, accelerometer {bias,
// scale_factor}, gyroscope {bias}}] (the accepted runs of those kinds that have a
// temperature), runs_without_temperature, trend (straight lines across runs, null
// below three temperatures), thermal_model ({run_id, accelerometer, gyroscope,
// explains}: the current thermal run's models and the spread they remove, null
// without one), notes}. nullopt as for ComposeDrift.
Result<std::optional<nlohmann::json>> ComposeThermal(Store& store, const std::string& serial);

}  // namespace imucal
