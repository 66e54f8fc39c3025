#include "core/adjustment.h"

#include <cmath>

namespace imucal {
namespace {

// |C| applied to per-axis spreads: each corrected axis mixes the raw axes.
std::optional<double> Through(const Eigen::Matrix3d& C, int row,
                              const std::array<ChannelSummary, kChannelCount>& ch, int first,
                              std::optional<double> ChannelSummary::*field) {
  double var = 0;
  for (int j = 0; j < 3; ++j) {
    const std::optional<double>& v = ch[first + j].*field;
    if (!v) return std::nullopt;
    var += C(row, j) * C(row, j) * *v * *v;
  }
  return std::sqrt(var);
}

void CorrectTriad(const Correction& c, int first, PositionSummary* s) {
  const std::array<ChannelSummary, kChannelCount> raw = s->channels;
  const Eigen::Vector3d mean(raw[first].mean, raw[first + 1].mean, raw[first + 2].mean);
  const Eigen::Vector3d x = Apply(c, mean);
  for (int i = 0; i < 3; ++i) {
    ChannelSummary& ch = s->channels[first + i];
    ch.mean = x[i];
    ch.std = Through(c.matrix, i, raw, first, &ChannelSummary::std);
    ch.std_error = Through(c.matrix, i, raw, first, &ChannelSummary::std_error);
  }
}

}  // namespace

Result<SixPositionCalibration> CalibrateCorrected(const SixPositionCalibration& run,
                                                  const Correction& accel, const Correction& gyro,
                                                  const SixPositionOptions& options) {
  std::vector<PositionSummary> poses;
  for (const CalibratedPosition& p : run.positions) {
    PositionSummary s = p.summary;
    s.label = p.orientation;
    CorrectTriad(accel, 0, &s);
    CorrectTriad(gyro, 3, &s);
    poses.push_back(std::move(s));
  }
  return CalibrateSixPosition(std::move(poses), options);
}

Result<RateTableCalibration> CalibrateCorrected(std::vector<RateStep> steps, const Correction& gyro,
                                                const RateTableOptions& options) {
  for (RateStep& s : steps) CorrectTriad(gyro, 3, &s.summary);
  return CalibrateRateTable(steps, options);
}

std::string_view Name(DecisionRule rule) {
  return rule == DecisionRule::kGuarded ? "guarded" : "simple";
}

std::optional<DecisionRule> ParseDecisionRule(std::string_view name) {
  if (name == "simple") return DecisionRule::kSimple;
  if (name == "guarded") return DecisionRule::kGuarded;
  return std::nullopt;
}

std::string_view Name(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConditional: return "conditional";
    case Verdict::kFail: return "fail";
    case Verdict::kPass: break;
  }
  return "pass";
}

Verdict Judge(double value, double expanded_uncertainty, double tolerance, DecisionRule rule) {
  const double v = std::abs(value);
  if (!(v <= tolerance)) return Verdict::kFail;  // NaN fails
  if (rule == DecisionRule::kGuarded && v > tolerance - expanded_uncertainty) {
    return Verdict::kConditional;
  }
  return Verdict::kPass;
}

Verdict Worst(Verdict a, Verdict b) { return static_cast<int>(a) > static_cast<int>(b) ? a : b; }

}  // namespace imucal
