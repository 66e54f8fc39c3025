// JSON of thermal calibrations (kind thermal), and back for the stored model.
#pragma once

#include <nlohmann/json.hpp>

#include "core/status.h"
#include "core/thermal.h"

namespace imucal {

// {order, reference_temperature_c, temperature_range_c [min, max], coefficients
// [[c_1..c_n] x, y, z], coefficient_std_errors (the same shape), residual_rms [x, y,
// z], unit ("m/s2" or "rad/s": of Δb; c_k is that per °C^k), random_walk_included}.
nlohmann::json ThermalModelJson(const ThermalModel& model, const char* unit);
// The model from that object: kMalformed, naming the field, when it is not one.
Result<ThermalModel> ThermalModelFromJson(const nlohmann::json& j);

// kind, accelerometer {thermal}, gyroscope {thermal}, order_criterion, bin_width_c,
// smoothing_s, temperature_lag_s, lag_source, max_rate_c_per_min, duration_s,
// gravity_direction, bins [{temperature_c, accel_m_s2, gyro_rad_s, samples}].
nlohmann::json ToJson(const ThermalCalibration& calibration);

}  // namespace imucal
