// JSON of Allan-deviation analyses (kind allan) and rate-table calibrations (kind
// rate_table).
#pragma once

#include <array>

#include <nlohmann/json.hpp>

#include "core/allan.h"
#include "core/rate_table.h"

namespace imucal {

// The units of a noise term: SI, and the datasheet unit with the factor to it.
struct NoiseTermUnits {
  const char* si;
  const char* datasheet;
  double to_datasheet;
};
// sensor 0 accelerometer, 1 gyroscope; term 0 random walk (N), 1 bias instability
// (B), 2 rate random walk (K).
const NoiseTermUnits& UnitsOf(int sensor, int term);

// The terms' names in JSON, and in profiles' tolerances, by term index.
inline constexpr std::array<const char*, 3> kNoiseTermNames = {"random_walk", "bias_instability",
                                                               "rate_random_walk"};
const NoiseTerm& TermOf(const AllanAnalysis& analysis, int term);

// kind, tau0_s, samples, channels {Acc_X…Gyr_Z: {unit, points [{tau_s, cluster,
// deviation, edf, low, high, noise}], noise_terms {random_walk, bias_instability,
// rate_random_walk: {resolved, value, low, high, unit, tau_s, in {value, low, high,
// unit}} or {resolved: false, reason}}}}. Values in SI; `in` gives each term in the
// unit datasheets use (deg/√h, deg/h, deg/h/√h; m/s/√h, mg, mg/√h).
nlohmann::json ToJson(const RecordingAllan& allan);

// kind, latitude_deg, earth_rate_up_rad_s, gyroscope {bias, scale_factor,
// misalignment, *_std_error, correction} (null without steps about all three axes,
// with gyroscope_reason), axes {x, y, z: {bias_rad_s, scale_factor, pairs,
// asymmetry_ppm, nonlinearity_ppm, …} or null}, steps [...]. SI units.
nlohmann::json ToJson(const RateTableCalibration& calibration, double latitude_deg);

}  // namespace imucal
