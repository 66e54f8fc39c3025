// Allan analyses and rate-table calibrations to JSON.
#include "domain/noise_json.h"

#include <cmath>

#include "core/units.h"
#include "domain/eigen_json.h"

namespace imucal {
namespace {

using nlohmann::json;
using json_of::Mat;
using json_of::Opt;
using json_of::Vec;

constexpr double kDegPerRad = 1 / kRadPerDeg;

// [sensor][term]: random walk, bias instability, rate random walk.
constexpr NoiseTermUnits kUnits[2][3] = {
    {{"m/s2/sqrt(Hz)", "m/s/sqrt(h)", 60},
     {"m/s2", "mg", 1000 / kStandardGravity_m_s2},
     {"m/s3/sqrt(Hz)", "mg/sqrt(h)", 1000 / kStandardGravity_m_s2 * 60}},
    {{"rad/s/sqrt(Hz)", "deg/sqrt(h)", kDegPerRad * 60},
     {"rad/s", "deg/h", kDegPerRad * 3600},
     {"rad/s2/sqrt(Hz)", "deg/h/sqrt(h)", kDegPerRad * 3600 * 60}},
};

json TermJson(const NoiseTerm& t, const NoiseTermUnits& u) {
  if (!t.resolved) return {{"resolved", false}, {"reason", t.reason}};
  return {{"resolved", true},
          {"value", t.value},
          {"low", t.low},
          {"high", t.high},
          {"unit", u.si},
          {"tau_s", t.tau_s},
          {"in",
           {{"value", t.value * u.to_datasheet},
            {"low", t.low * u.to_datasheet},
            {"high", t.high * u.to_datasheet},
            {"unit", u.datasheet}}}};
}

json AxisJson(const std::optional<AxisRateCalibration>& a) {
  if (!a) return nullptr;
  json pairs = json::array();
  for (const auto& p : a->pairs) {
    pairs.push_back({{"rate_deg_s", p.rate_rad_s * kDegPerRad},
                     {"scale_factor", p.scale_factor},
                     {"bias_rad_s", p.bias_rad_s}});
  }
  return {{"bias_rad_s", a->bias_rad_s},
          {"bias_std_error", Opt(a->bias_std_error)},
          {"scale_factor", a->scale_factor},
          {"scale_factor_std_error", Opt(a->scale_factor_std_error)},
          {"pairs", pairs},
          {"asymmetry_ppm", Opt(a->asymmetry_ppm)},
          {"asymmetry_reason", a->asymmetry_reason},
          {"nonlinearity_ppm", Opt(a->nonlinearity_ppm)},
          {"nonlinearity_reason", a->nonlinearity_reason}};
}

}  // namespace

const NoiseTermUnits& UnitsOf(int sensor, int term) { return kUnits[sensor][term]; }

const NoiseTerm& TermOf(const AllanAnalysis& a, int term) {
  return term == 0 ? a.random_walk : term == 1 ? a.bias_instability : a.rate_random_walk;
}

json ToJson(const RecordingAllan& allan) {
  json channels = json::object();
  std::int64_t samples = 0;
  for (int c = 0; c < kChannelCount; ++c) {
    if (!allan.channels[c]) continue;
    const AllanAnalysis& a = *allan.channels[c];
    samples = a.samples;
    const int sensor = c / 3;
    json points = json::array();
    for (const AllanPoint& p : a.points) {
      points.push_back({{"tau_s", p.tau_s},
                        {"cluster", p.cluster},
                        {"deviation", p.deviation},
                        {"edf", p.edf},
                        {"low", p.low},
                        {"high", p.high},
                        {"noise", Name(p.noise)}});
    }
    json terms = json::object();
    for (int t = 0; t < 3; ++t) terms[kNoiseTermNames[t]] = TermJson(TermOf(a, t), UnitsOf(sensor, t));
    channels[kChannelNames[c]] = {
        {"unit", sensor == 0 ? "m/s2" : "rad/s"},
        {"points", points},
        {"noise_terms", terms}};
  }
  json j = {{"tau0_s", allan.tau0_s},
            {"samples", samples},
            {"statistic", "overlapping Allan deviation, 68 % chi-square intervals"},
            {"channels", channels}};
  if (!allan.device_id.empty()) j["device_id"] = allan.device_id;
  return j;
}

json ToJson(const RateTableCalibration& cal, double latitude_deg) {
  json gyro = nullptr;
  if (cal.full) {
    const RateTableCalibration::Full& f = *cal.full;
    gyro = {{"bias", Vec(f.bias)},
            {"bias_std_error", Vec(f.bias_std_error)},
            {"scale_factor", Vec(f.scale_factor)},
            {"scale_factor_std_error", Vec(f.scale_factor_std_error)},
            {"scale_factor_observable", true},
            {"misalignment", Mat(f.misalignment)},
            {"misalignment_std_error", Mat(f.misalignment_std_error)},
            {"correction", json_of::CorrectionJson(f.correction, "rad/s", "rad/s")}};
  }
  json steps = json::array();
  for (const RateTableStepResult& s : cal.steps) {
    steps.push_back({{"file", s.file},
                     {"axis", Name(s.axis)},
                     {"rate_deg_s", s.rate_rad_s * kDegPerRad},
                     {"true_rate_rad_s", Vec(s.true_rate_rad_s)},
                     {"measured_rad_s", Vec(s.measured_rad_s)},
                     {"residual_rad_s", Vec(s.residual_rad_s)}});
  }
  return {{"latitude_deg", latitude_deg},
          {"earth_rate_up_rad_s", cal.earth_rate_up_rad_s},
          {"gyroscope", gyro},
          {"gyroscope_reason", cal.full_reason},
          {"axes", {{"x", AxisJson(cal.axes[0])}, {"y", AxisJson(cal.axes[1])},
                    {"z", AxisJson(cal.axes[2])}}},
          {"steps", steps}};
}

}  // namespace imucal
