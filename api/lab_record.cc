#include "api/lab_record.h"

#include <string>
#include <vector>

#include "api/eigen_json.h"
#include "core/adjustment.h"

namespace imucal {
namespace {

using json_of::Mat;
using json_of::Opt;
using json_of::Vec;
using nlohmann::json;

constexpr double kCoverageProbability = 0.95;

json AccelJson(const AccelUncertainty& u, double k) {
  return {{"bias", Vec(Eigen::Vector3d(k * u.bias))},
          {"scale_factor", Vec(Eigen::Vector3d(k * u.scale_factor))},
          {"misalignment", Mat(Eigen::Matrix3d(k * u.misalignment))}};
}

json GyroJson(const GyroUncertainty& u, double k) {
  return {{"bias", Vec(Eigen::Vector3d(k * u.bias))},
          {"scale_factor", u.scale_factor ? Vec(Eigen::Vector3d(k * *u.scale_factor)) : json(nullptr)}};
}

json BudgetJson(const UncertaintyBudget& b) {
  json contributions = json::array();
  for (const UncertaintyContribution& c : b.contributions) {
    contributions.push_back({{"source", c.source},
                             {"basis", c.basis},
                             {"evaluated", c.evaluated},
                             {"accelerometer", AccelJson(c.accelerometer, 1)},
                             {"gyroscope", GyroJson(c.gyroscope, 1)}});
  }
  const double k = b.coverage_factor;
  return {{"coverage_factor", k},
          {"coverage_probability", kCoverageProbability},
          {"method", "JCGM 100:2008 (GUM), first-order propagation of each contribution; "
                     "expanded = coverage_factor x combined standard uncertainty"},
          {"expanded", {{"accelerometer", AccelJson(b.accelerometer, k)},
                        {"gyroscope", GyroJson(b.gyroscope, k)}}},
          {"standard", {{"accelerometer", AccelJson(b.accelerometer, 1)},
                        {"gyroscope", GyroJson(b.gyroscope, 1)}}},
          {"budget", contributions}};
}

// One parameter judged: its value, U and tolerance.
struct Judged {
  std::string parameter, unit;
  double value, expanded, tolerance;
};

json ConformityJson(const std::vector<Judged>& items, DecisionRule rule) {
  json parameters = json::array();
  Verdict overall = Verdict::kPass;
  for (const Judged& j : items) {
    const Verdict v = Judge(j.value, j.expanded, j.tolerance, rule);
    overall = Worst(overall, v);
    parameters.push_back({{"parameter", j.parameter},
                          {"unit", j.unit},
                          {"value", j.value},
                          {"expanded_uncertainty", j.expanded},
                          {"tolerance", j.tolerance},
                          {"verdict", Name(v)}});
  }
  return {{"decision_rule", Name(rule)},
          {"rule_text", rule == DecisionRule::kGuarded
                            ? "guarded acceptance (ILAC-G8, JCGM 106), guard band w = U: pass "
                              "when |value| <= tolerance - U, conditional when within the guard "
                              "band, fail when |value| > tolerance"
                            : "simple acceptance (ILAC-G8, JCGM 106): pass when |value| <= "
                              "tolerance, else fail; the uncertainty is stated, not used"},
          {"verdict", Name(overall)},
          {"parameters", parameters}};
}

// The errors of `errors` judged against the tolerances the profile sets.
std::vector<Judged> Items(const SixPositionCalibration& errors, const UncertaintyBudget& u,
                          const Tolerances& t) {
  std::vector<Judged> items;
  const double k = u.coverage_factor;
  const char* axes = "xyz";
  const auto each_axis = [&](const std::optional<double>& tolerance, const std::string& name,
                             const char* unit, const Eigen::Vector3d& value,
                             const Eigen::Vector3d& standard) {
    if (!tolerance) return;
    for (int i = 0; i < 3; ++i) {
      items.push_back({name + "." + axes[i], unit, value[i], k * standard[i], *tolerance});
    }
  };
  const AccelCalibration& a = errors.accelerometer;
  each_axis(t.accel_bias_m_s2, "accelerometer.bias", "m/s2", a.bias, u.accelerometer.bias);
  each_axis(t.accel_scale_factor, "accelerometer.scale_factor", "1", a.scale_factor,
            u.accelerometer.scale_factor);
  if (t.accel_misalignment_rad) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i == j) continue;
        items.push_back({std::string("accelerometer.misalignment.") + axes[i] + axes[j], "rad",
                         a.misalignment(i, j), k * u.accelerometer.misalignment(i, j),
                         *t.accel_misalignment_rad});
      }
    }
  }
  each_axis(t.gyro_bias_rad_s, "gyroscope.bias", "rad/s", errors.gyroscope.bias, u.gyroscope.bias);
  if (errors.gyroscope.scale_factor && u.gyroscope.scale_factor) {
    each_axis(t.gyro_scale_factor, "gyroscope.scale_factor", "1", *errors.gyroscope.scale_factor,
              *u.gyroscope.scale_factor);
  }
  return items;
}

json ErrorsJson(const SixPositionCalibration& e) {
  return {{"accelerometer",
           {{"unit", "m/s2"},
            {"bias", Vec(e.accelerometer.bias)},
            {"scale_factor", Vec(e.accelerometer.scale_factor)},
            {"misalignment", Mat(e.accelerometer.misalignment)},
            {"residual_rms_m_s2", Opt(e.accelerometer.residual_rms_m_s2)}}},
          {"gyroscope",
           {{"unit", "rad/s"},
            {"bias", Vec(e.gyroscope.bias)},
            {"scale_factor", Vec(e.gyroscope.scale_factor)}}}};
}

// as_found or as_left: the errors with `accel` and `gyro` applied, judged. A
// correction so far off that the corrected poses are no longer a six-position
// test (a tilt or |f| past the run's limits) gives {basis, applied, error}: the
// run itself stays good.
json Block(const SixPositionCalibration& run, const SixPositionOptions& options,
           const Correction& accel, const Correction& gyro, const std::string& basis,
           const json& applied, const std::optional<UncertaintyBudget>& u,
           const std::optional<EffectiveProfile>& profile) {
  Result<SixPositionCalibration> errors = CalibrateCorrected(run, accel, gyro, options);
  if (!errors.ok()) {
    return {{"basis", basis}, {"applied", applied}, {"error", errors.status().message()}};
  }
  json block = ErrorsJson(*errors);
  block["basis"] = basis;
  block["applied"] = applied;
  block["conformity"] = nullptr;
  if (u && profile) {
    const std::vector<Judged> items = Items(*errors, *u, profile->profile.tolerances);
    if (!items.empty()) block["conformity"] = ConformityJson(items, profile->profile.decision_rule);
  }
  return block;
}

}  // namespace

void AddLabRecord(const SixPositionCalibration& run, const SixPositionOptions& options,
                  UncertaintyInputs uncertainty, const LabContext& lab, json* document) {
  if (lab.profile) {
    uncertainty.accel_bias_tempco_m_s2_per_c = lab.profile->profile.accel_bias_tempco_m_s2_per_c;
    uncertainty.gyro_bias_tempco_rad_s_per_c = lab.profile->profile.gyro_bias_tempco_rad_s_per_c;
  }
  std::optional<UncertaintyBudget> budget;
  if (Result<UncertaintyBudget> b = SixPositionUncertainty(run, uncertainty); b.ok()) {
    budget = *b;
    (*document)["uncertainty"] = BudgetJson(*b);
  } else {
    (*document)["uncertainty"] = nullptr;
    (*document)["uncertainty_note"] = b.status().message();
  }
  (*document)["profile"] =
      lab.profile ? json{{"document", lab.profile->document}, {"sources", lab.profile->sources}}
                  : json(nullptr);
  const SensorCorrections none;  // identity, no offset
  (*document)["as_found"] =
      lab.applied ? Block(run, options, lab.applied->accel, lab.applied->gyro,
                          "with the calibration the device was using", lab.applied_sources,
                          budget, lab.profile)
                  : Block(run, options, none.accel, none.gyro,
                          "with no correction: the device had no calibration in this service",
                          nullptr, budget, lab.profile);
  (*document)["as_left"] = Block(run, options, run.accelerometer.correction,
                                 run.gyroscope.correction, "with this run's correction", nullptr,
                                 budget, lab.profile);
}

}  // namespace imucal
