#include "domain/lab_record.h"

#include <functional>
#include <string>
#include <vector>

#include "core/adjustment.h"
#include "domain/eigen_json.h"
#include "domain/noise_json.h"

namespace imucal {
namespace {

using json_of::Mat;
using json_of::Opt;
using json_of::Vec;
using nlohmann::json;

constexpr double kCoverageProbability = 0.95;

json AccelJson(const std::optional<AccelUncertainty>& u, double k) {
  if (!u) return nullptr;
  return {{"bias", Vec(Eigen::Vector3d(k * u->bias))},
          {"scale_factor", Vec(Eigen::Vector3d(k * u->scale_factor))},
          {"misalignment", Mat(Eigen::Matrix3d(k * u->misalignment))}};
}

json GyroJson(const GyroUncertainty& u, double k) {
  return {{"bias", Vec(Eigen::Vector3d(k * u.bias))},
          {"scale_factor", u.scale_factor ? Vec(Eigen::Vector3d(k * *u.scale_factor)) : json(nullptr)},
          {"misalignment", u.misalignment ? Mat(Eigen::Matrix3d(k * *u.misalignment)) : json(nullptr)}};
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

// What a run shows with a correction applied: its parameters, read as errors.
struct Errors {
  struct Accel {
    Eigen::Vector3d bias, scale_factor;
    Eigen::Matrix3d misalignment;
    std::optional<double> residual_rms_m_s2;
  };
  std::optional<Accel> accelerometer;  // none from a rate table
  Eigen::Vector3d gyro_bias;
  std::optional<Eigen::Vector3d> gyro_scale_factor;  // when observable
  std::optional<Eigen::Matrix3d> gyro_misalignment;  // rate table
};

Errors ErrorsOf(const SixPositionCalibration& e) {
  const AccelCalibration& a = e.accelerometer;
  return {Errors::Accel{a.bias, a.scale_factor, a.misalignment, a.residual_rms_m_s2},
          e.gyroscope.bias, e.gyroscope.scale_factor, std::nullopt};
}

Errors ErrorsOf(const RateTableCalibration::Full& f) {
  return {std::nullopt, f.bias, f.scale_factor, f.misalignment};
}

// The errors judged against the tolerances the profile sets, where the run
// reports the parameter and states its uncertainty.
std::vector<Judged> Items(const Errors& errors, const UncertaintyBudget& u, const Tolerances& t) {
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
  const auto off_diagonal = [&](const std::optional<double>& tolerance, const std::string& name,
                                const Eigen::Matrix3d& value, const Eigen::Matrix3d& standard) {
    if (!tolerance) return;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i == j) continue;
        items.push_back({name + "." + axes[i] + axes[j], "rad", value(i, j), k * standard(i, j),
                         *tolerance});
      }
    }
  };
  if (errors.accelerometer && u.accelerometer) {
    const Errors::Accel& a = *errors.accelerometer;
    each_axis(t.accel_bias_m_s2, "accelerometer.bias", "m/s2", a.bias, u.accelerometer->bias);
    each_axis(t.accel_scale_factor, "accelerometer.scale_factor", "1", a.scale_factor,
              u.accelerometer->scale_factor);
    off_diagonal(t.accel_misalignment_rad, "accelerometer.misalignment", a.misalignment,
                 u.accelerometer->misalignment);
  }
  each_axis(t.gyro_bias_rad_s, "gyroscope.bias", "rad/s", errors.gyro_bias, u.gyroscope.bias);
  if (errors.gyro_scale_factor && u.gyroscope.scale_factor) {
    each_axis(t.gyro_scale_factor, "gyroscope.scale_factor", "1", *errors.gyro_scale_factor,
              *u.gyroscope.scale_factor);
  }
  if (errors.gyro_misalignment && u.gyroscope.misalignment) {
    off_diagonal(t.gyro_misalignment_rad, "gyroscope.misalignment", *errors.gyro_misalignment,
                 *u.gyroscope.misalignment);
  }
  return items;
}

json ErrorsJson(const Errors& e) {
  json accel = nullptr;
  if (const std::optional<Errors::Accel>& a = e.accelerometer) {
    accel = {{"unit", "m/s2"},
             {"bias", Vec(a->bias)},
             {"scale_factor", Vec(a->scale_factor)},
             {"misalignment", Mat(a->misalignment)},
             {"residual_rms_m_s2", Opt(a->residual_rms_m_s2)}};
  }
  return {{"accelerometer", accel},
          {"gyroscope",
           {{"unit", "rad/s"},
            {"bias", Vec(e.gyro_bias)},
            {"scale_factor", Vec(e.gyro_scale_factor)},
            {"misalignment", Mat(e.gyro_misalignment)}}}};
}

// as_found or as_left: the errors a correction leaves, judged. A correction so far
// off that the corrected poses or steps no longer make a test (a tilt or |f| past
// the run's limits, a step turning about another axis) gives {basis, applied,
// error}: the run itself stays good.
json Block(const Result<Errors>& errors, const std::string& basis, const json& applied,
           const std::optional<UncertaintyBudget>& u, const std::optional<EffectiveProfile>& profile) {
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

json ProfileJson(const LabContext& lab) {
  return lab.profile ? json{{"document", lab.profile->document}, {"sources", lab.profile->sources}}
                     : json(nullptr);
}

// The budget, the profile and both blocks into the document. `errors_with` gives
// the errors the run shows with an accelerometer and a gyroscope correction applied.
void AddRecord(const Result<UncertaintyBudget>& budget, const LabContext& lab,
               const Correction& own_accel, const Correction& own_gyro,
               const std::function<Result<Errors>(const Correction&, const Correction&)>& errors_with,
               json* document) {
  std::optional<UncertaintyBudget> u;
  if (budget.ok()) {
    u = *budget;
    (*document)["uncertainty"] = BudgetJson(*budget);
  } else {
    (*document)["uncertainty"] = nullptr;
    (*document)["uncertainty_note"] = budget.status().message();
  }
  (*document)["profile"] = ProfileJson(lab);
  const SensorCorrections none;  // identity, no offset
  (*document)["as_found"] =
      lab.applied ? Block(errors_with(lab.applied->accel, lab.applied->gyro),
                          "with the calibration the device was using", lab.applied_sources, u,
                          lab.profile)
                  : Block(errors_with(none.accel, none.gyro),
                          "with no correction: the device had no calibration in this service",
                          nullptr, u, lab.profile);
  (*document)["as_left"] = Block(errors_with(own_accel, own_gyro), "with this run's correction",
                                 nullptr, u, lab.profile);
}

void TakeProfileCoefficients(const LabContext& lab, UncertaintyInputs* uncertainty) {
  if (!lab.profile) return;
  uncertainty->accel_bias_tempco_m_s2_per_c = lab.profile->profile.accel_bias_tempco_m_s2_per_c;
  uncertainty->gyro_bias_tempco_rad_s_per_c = lab.profile->profile.gyro_bias_tempco_rad_s_per_c;
}

}  // namespace

void AddLabRecord(const SixPositionCalibration& run, const SixPositionOptions& options,
                  UncertaintyInputs uncertainty, const LabContext& lab, json* document) {
  TakeProfileCoefficients(lab, &uncertainty);
  AddRecord(SixPositionUncertainty(run, uncertainty), lab, run.accelerometer.correction,
            run.gyroscope.correction,
            [&](const Correction& accel, const Correction& gyro) -> Result<Errors> {
              Result<SixPositionCalibration> e = CalibrateCorrected(run, accel, gyro, options);
              if (!e.ok()) return e.status();
              return ErrorsOf(*e);
            },
            document);
}

void AddLabRecord(const std::vector<RateStep>& steps, const RateTableOptions& options,
                  const RateTableCalibration& run, UncertaintyInputs uncertainty,
                  const LabContext& lab, json* document) {
  TakeProfileCoefficients(lab, &uncertainty);
  const Correction own_gyro = run.full ? run.full->correction : Correction{};
  AddRecord(RateTableUncertainty(steps, options, run, uncertainty), lab, Correction{}, own_gyro,
            [&](const Correction&, const Correction& gyro) -> Result<Errors> {
              if (!run.full) return Status::InvalidInput("no full model: " + run.full_reason);
              Result<RateTableCalibration> e = CalibrateCorrected(steps, gyro, options);
              if (!e.ok()) return e.status();
              if (!e->full) return Status::InvalidInput("no full model: " + e->full_reason);
              return ErrorsOf(*e->full);
            },
            document);
}

void AddNoiseConformity(const RecordingAllan& allan, const LabContext& lab, json* document) {
  (*document)["profile"] = ProfileJson(lab);
  (*document)["conformity"] = nullptr;
  if (!lab.profile) return;
  const Tolerances& t = lab.profile->profile.tolerances;
  std::vector<Judged> items;
  for (int c = 0; c < kChannelCount; ++c) {
    if (!allan.channels[c]) continue;
    const int sensor = c / 3;
    for (int term = 0; term < 3; ++term) {
      const std::optional<double>& limit = (sensor == 0 ? t.accel_noise : t.gyro_noise)[term];
      const NoiseTerm& n = TermOf(*allan.channels[c], term);
      if (!limit || !n.resolved) continue;
      items.push_back({std::string(sensor == 0 ? "accelerometer." : "gyroscope.") +
                           kNoiseTermNames[term] + "." + char('x' + c % 3),
                       UnitsOf(sensor, term).si, n.value, kCoverageFactor * (n.high - n.low) / 2,
                       *limit});
    }
  }
  if (!items.empty()) (*document)["conformity"] = ConformityJson(items, lab.profile->profile.decision_rule);
}

}  // namespace imucal
