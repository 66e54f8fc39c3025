// As found and as left (ISO/IEC 17025 7.8.4.1): the errors a six-position or
// rate-table run shows with a correction applied to its poses or steps. With the correction the device was using
// they are its errors as found; with the run's own correction, as left.
#pragma once

#include <optional>
#include <string_view>

#include "core/correction.h"
#include "core/rate_table.h"
#include "core/six_position.h"
#include "core/status.h"

namespace imucal {

// Corrects every pose's means, x = C (u − b) (standard errors and deviations taken
// through |C|), and calibrates the corrected poses with `options`: the result's
// biases, scale factors and misalignments are the errors that remain.
Result<SixPositionCalibration> CalibrateCorrected(const SixPositionCalibration& run,
                                                  const Correction& accel, const Correction& gyro,
                                                  const SixPositionOptions& options);

// The same for a rate table's steps, with the gyroscope's correction.
Result<RateTableCalibration> CalibrateCorrected(std::vector<RateStep> steps, const Correction& gyro,
                                                const RateTableOptions& options);

// Decision rules of ILAC-G8 / JCGM 106 (ISO/IEC Guide 98-4) for |value| against a
// symmetric tolerance T with expanded uncertainty U.
//   kSimple:  pass when |value| <= T, else fail (the uncertainty is reported, not used).
//   kGuarded: guard band w = U. Pass when |value| <= T − U; fail when |value| > T;
//             conditional between: inside the guard band, where a pass cannot be
//             stated with 95 % confidence.
enum class DecisionRule { kSimple, kGuarded };
std::string_view Name(DecisionRule rule);  // "simple", "guarded"
std::optional<DecisionRule> ParseDecisionRule(std::string_view name);

enum class Verdict { kPass, kConditional, kFail };
std::string_view Name(Verdict verdict);  // "pass", "conditional", "fail"

Verdict Judge(double value, double expanded_uncertainty, double tolerance, DecisionRule rule);

// The worst of two verdicts (fail over conditional over pass).
Verdict Worst(Verdict a, Verdict b);

}  // namespace imucal
