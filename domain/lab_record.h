// The lab record of a six-position or rate-table run (ISO/IEC 17025 7.8): its
// uncertainty budget, its errors as found (with the correction the device was
// using) and as left (with the run's own), and each judged against the device's
// profile; and the noise terms of an Allan run judged against their limits.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/allan.h"
#include "core/rate_table.h"
#include "core/six_position.h"
#include "core/uncertainty.h"
#include "domain/calibration_json.h"
#include "domain/profiles.h"

namespace imucal {

// What the device is held to and was using when a run of it arrives.
struct LabContext {
  std::optional<EffectiveProfile> profile;
  // The correction the device applies now (its lookup) and the lookup's
  // `sources`; nullopt when it has none yet.
  std::optional<SensorCorrections> applied;
  nlohmann::json applied_sources;
};

// Asked, by a kind that keeps a lab record, with the product code its recordings'
// header named ("" when none). Empty for /v1/calibrate, where there is no device.
using LabContextSource = std::function<Result<LabContext>(const std::string& product_code)>;

// Adds to a standard-mode six-position document: `uncertainty` ({coverage_factor,
// coverage_probability, expanded, standard, budget[]}, or null with
// `uncertainty_note`), `as_found` and `as_left` ({basis, applied, accelerometer
// {bias, scale_factor, misalignment, residual_rms_m_s2}, gyroscope {bias,
// scale_factor, misalignment (null)}, conformity}, or {basis, applied, error} when
// the correction applied leaves no six-position test to calibrate), and `profile`
// (its document and sources, or null). Conformity is {decision_rule, rule_text,
// verdict, parameters [{parameter, unit, value, expanded_uncertainty, tolerance,
// verdict}]}, or null when there is no profile with tolerances, or no uncertainty
// to judge with. The as-found errors share the run's budget: the same poses, moved
// by a constant correction.
void AddLabRecord(const SixPositionCalibration& run, const SixPositionOptions& options,
                  UncertaintyInputs uncertainty, const LabContext& lab,
                  nlohmann::json* document);

// The same for a rate table's full model, of the gyroscope alone: accelerometer
// null in every block, gyroscope {bias, scale_factor, misalignment}; the as-found
// errors apply the gyroscope correction the device was using to the steps.
void AddLabRecord(const std::vector<RateStep>& steps, const RateTableOptions& options,
                  const RateTableCalibration& run, UncertaintyInputs uncertainty,
                  const LabContext& lab, nlohmann::json* document);

// Adds to an Allan document `profile` (or null) and `conformity`: each resolved
// noise term whose limit the profile sets, judged by its decision rule with
// U = k (high − low) / 2, half its 68 % chi-square interval expanded, and the
// parameter named "gyroscope.random_walk.x" and so on; null without such a limit.
// No as found or as left: a correction does not change the noise.
void AddNoiseConformity(const RecordingAllan& allan, const LabContext& lab,
                        nlohmann::json* document);

}  // namespace imucal
