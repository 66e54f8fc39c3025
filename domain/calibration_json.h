// JSON mapping of calibrations and run-to-run statistics (DESIGN.md, "The service").
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/correction.h"
#include "core/multi_position.h"
#include "core/run_to_run.h"
#include "core/six_position.h"
#include "core/status.h"

namespace imucal {

// The calibration object: accelerometer.{bias, scale_factor, misalignment, correction,
// two_position, ...}, gyroscope.{bias, scale_factor | null, scale_factor_observable, ...},
// gravity_m_s2, latitude_deg, mode, positions[]. SI units; unknown values are null.
nlohmann::json ToJson(const SixPositionCalibration& calibration);

// A multi-position calibration in the same form (kind multi_position): each sensor's
// bias, scale_factor, misalignment (of u = (I + M) x + b, (I + M) = C⁻¹, in the
// reading's unit per SI unit) and correction {matrix C = T K, offset b}, plus the
// paper's own parameters under `tedaldi` {t, k, b, angles}, and the intervals.
// `accel_unit` and `gyro_unit` name the readings' units ("counts", "m/s2", ...).
nlohmann::json ToJson(const MultiPositionCalibration& calibration);

// differences[] {from_run, to_run, accelerometer {bias, scale_factor}, gyroscope {...}}
// and repeatability {accelerometer {bias_std, scale_factor_std, ...}, gyroscope {...}}.
nlohmann::json ToJson(const RunToRun& drift);

// Reads back what ToJson(SixPositionCalibration) wrote (plus run_id and recorded_at
// when present). `source` names the document in error messages.
Result<RunParameters> RunParametersFromJson(const nlohmann::json& calibration,
                                            const std::string& source);
// The parameters in the shape RunParametersFromJson reads (without run_id and
// recorded_at): {accelerometer {bias, scale_factor}, gyroscope {...}, temperature_c}.
nlohmann::json RunParametersJson(const RunParameters& run);

struct SensorCorrections {
  Correction accel;
  Correction gyro;
};
Result<SensorCorrections> CorrectionsFromJson(const nlohmann::json& calibration,
                                              const std::string& source);

}  // namespace imucal
