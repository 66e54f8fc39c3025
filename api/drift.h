// A device's run-to-run drift (GET /v1/devices/{serial}/drift): the seed's
// differences between consecutive runs and the repeatability statistics, over the
// accepted runs of the kinds that supply the lookup's accelerometer (so that the
// drift follows the runs a device is served from), and the noise terms of the
// kinds that supply its noise, oldest first.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "api/store.h"

namespace imucal {

// nullopt when the device has no accepted run of those kinds.
Result<std::optional<nlohmann::json>> ComposeDrift(Store& store, const std::string& serial);

}  // namespace imucal
