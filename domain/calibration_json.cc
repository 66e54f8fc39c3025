// Calibration and drift to and from JSON.
#include "domain/calibration_json.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "domain/eigen_json.h"
#include "domain/rfc3339.h"

namespace imucal {
namespace {

using nlohmann::json;

using json_of::CorrectionJson;
using json_of::Mat;
using json_of::Opt;
using json_of::Vec;

json PositionJson(const CalibratedPosition& p) {
  const PositionSummary& s = p.summary;
  json outliers = json::object(), kept = json::object(), missing = json::object();
  Eigen::Vector3d std_dev[2], std_err[2];
  bool have_std = true, have_err = true;
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelSummary& ch = s.channels[c];
    outliers[kChannelNames[c]] = ch.outliers_removed;
    missing[kChannelNames[c]] = ch.missing;
    kept[kChannelNames[c]] = Opt(ch.samples);
    have_std = have_std && ch.std.has_value();
    have_err = have_err && ch.std_error.has_value() && std::isfinite(*ch.std_error);
    std_dev[c / 3][c % 3] = ch.std.value_or(0);
    std_err[c / 3][c % 3] = ch.std_error.value_or(0);
  }
  json j = {{"file", s.file},
            {"orientation", Name(p.orientation)},
            {"tilt_deg", p.tilt_deg},
            {"samples", s.rows},
            {"samples_kept", kept},
            {"outliers_removed", outliers},
            {"samples_missing", missing},
            {"accel_mean", Vec(s.accel_mean())},
            {"gyro_mean", Vec(s.gyro_mean())},
            {"accel_std", have_std ? Vec(std_dev[0]) : json(nullptr)},
            {"gyro_std", have_std ? Vec(std_dev[1]) : json(nullptr)},
            {"accel_std_error", have_err ? Vec(std_err[0]) : json(nullptr)},
            {"gyro_std_error", have_err ? Vec(std_err[1]) : json(nullptr)},
            {"accel_residual_m_s2", Vec(p.accel_residual_m_s2)}};
  if (!s.device_id.empty()) j["device_id"] = s.device_id;
  j["temperature_c"] = Opt(s.temperature_c);
  return j;
}

json StatsJson(const ParameterStats& s, const char* name) {
  const std::string n = name;
  return {{n + "_mean", Vec(s.mean)},
          {n + "_std", Vec(s.std)},
          {n + "_max_abs_difference", Vec(s.max_abs_difference)},
          {n + "_drift_per_day", Vec(s.drift_per_day)}};
}

// The value at a dotted path ("gyroscope.correction.offset"), or nullptr.
const json* Find(const json& doc, const std::string& path) {
  const json* v = &doc;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t dot = std::min(path.find('.', begin), path.size());
    const std::string key = path.substr(begin, dot - begin);
    if (!v->is_object() || !v->contains(key)) return nullptr;
    v = &(*v)[key];
    begin = dot + 1;
  }
  return v;
}

// Field access with messages that name the document and the field path.
Result<Eigen::Vector3d> ReadVec(const json& doc, const std::string& path,
                                const std::string& source) {
  const json* v = Find(doc, path);
  if (v == nullptr) return Status::InvalidInput(source + ": field " + path + " is missing");
  if (!v->is_array() || v->size() != 3 ||
      !std::all_of(v->begin(), v->end(), [](const json& x) { return x.is_number(); })) {
    return Status::InvalidInput(source + ": field " + path + " must be an array of 3 numbers");
  }
  return Eigen::Vector3d((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
}

Result<Correction> ReadCorrection(const json& doc, const std::string& sensor,
                                  const std::string& source) {
  const std::string path = sensor + ".correction.matrix";
  const json* m = Find(doc, path);
  if (m == nullptr) return Status::InvalidInput(source + ": field " + path + " is missing");
  Correction c;
  if (!m->is_array() || m->size() != 3) {
    return Status::InvalidInput(source + ": field " + path + " must be 3 rows of 3 numbers");
  }
  for (int i = 0; i < 3; ++i) {
    const json& r = (*m)[i];
    if (!r.is_array() || r.size() != 3 ||
        !std::all_of(r.begin(), r.end(), [](const json& x) { return x.is_number(); })) {
      return Status::InvalidInput(source + ": field " + path + " row " + std::to_string(i + 1) +
                                  " must be an array of 3 numbers");
    }
    for (int j = 0; j < 3; ++j) c.matrix(i, j) = r[j].get<double>();
  }
  Result<Eigen::Vector3d> offset = ReadVec(doc, sensor + ".correction.offset", source);
  if (!offset.ok()) return offset.status();
  c.offset = *offset;
  return c;
}

}  // namespace

json ToJson(const SixPositionCalibration& cal) {
  const AccelCalibration& a = cal.accelerometer;
  const GyroCalibration& g = cal.gyroscope;
  json positions = json::array();
  for (const CalibratedPosition& p : cal.positions) positions.push_back(PositionJson(p));
  return {
      {"mode", Name(cal.mode)},
      {"latitude_deg", cal.latitude_deg},
      {"height_m", cal.height_m},
      {"gravity_m_s2", cal.gravity_m_s2},
      {"gravity_source", Name(cal.gravity_source)},
      {"earth_rate_up_rad_s", cal.earth_rate_up_rad_s},
      {"temperature_c", Opt(cal.temperature_c)},
      {"accelerometer",
       {{"unit", "m/s2"},
        {"method", Name(a.method)},
        {"bias", Vec(a.bias)},
        {"bias_std_error", Vec(a.bias_std_error)},
        {"scale_factor", Vec(a.scale_factor)},
        {"scale_factor_std_error", Vec(a.scale_factor_std_error)},
        {"misalignment", Mat(a.misalignment)},
        {"misalignment_std_error", Mat(a.misalignment_std_error)},
        {"residual_rms_m_s2", Opt(a.residual_rms_m_s2)},
        {"correction", CorrectionJson(a.correction, "m/s2", "m/s2")},
        {"two_position",
         {{"bias", Vec(a.two_position.bias)},
          {"bias_std_error", Vec(a.two_position.bias_std_error)},
          {"scale_factor", Vec(a.two_position.scale_factor)},
          {"scale_factor_std_error", Vec(a.two_position.scale_factor_std_error)}}}}},
      {"gyroscope",
       {{"unit", "rad/s"},
        {"bias", Vec(g.bias)},
        {"bias_std_error", Vec(g.bias_std_error)},
        {"scale_factor", Vec(g.scale_factor)},
        {"scale_factor_std_error", Vec(g.scale_factor_std_error)},
        {"scale_factor_observable", g.scale_factor_observable},
        {"scale_factor_snr", Vec(g.scale_factor_snr)},
        {"scale_factor_note", g.scale_factor_note},
        {"misalignment", nullptr},
        {"correction", CorrectionJson(g.correction, "rad/s", "rad/s")}}},
      {"positions", positions},
  };
}

namespace {

json TedaldiJson(const TedaldiTriad& t, const std::string& unit, const char* si_unit,
                 bool gyro) {
  static const char* kAccelAngles[] = {"alpha_yz", "alpha_zy", "alpha_zx"};
  static const char* kGyroAngles[] = {"gamma_yz", "gamma_zy", "gamma_xz",
                                      "gamma_zx", "gamma_xy", "gamma_yx"};
  json angles = json::object(), angle_se = json::object();
  for (std::size_t k = 0; k < t.misalignment.size(); ++k) {
    const char* name = gyro ? kGyroAngles[k] : kAccelAngles[k];
    angles[name] = t.misalignment[k];
    angle_se[name] = t.misalignment_std_error[k];
  }
  const Eigen::Matrix3d m = t.correction.matrix.inverse() - Eigen::Matrix3d::Identity();
  Eigen::Matrix3d off = m;
  off.diagonal().setZero();
  json j = {{"unit", unit},
            {"bias", Vec(t.bias)},
            {"bias_std_error", Vec(t.bias_std_error)},
            {"scale_factor", Vec(Eigen::Vector3d(m.diagonal()))},
            {"misalignment", Mat(off)},
            {"correction", CorrectionJson(t.correction, unit, si_unit)},
            {"tedaldi",
             {{"model", std::string(gyro ? "w" : "a") + " = T K (r - b)"},
              {"t", Mat(t.t)},
              {"k", Vec(t.scale)},
              {"k_std_error", Vec(t.scale_std_error)},
              {"b", Vec(t.bias)},
              {"angles_rad", angles},
              {"angles_std_error_rad", angle_se}}}};
  if (gyro) {
    j["scale_factor_observable"] = true;
    j["residual_rms_rad"] = t.residual_rms;
  } else {
    j["residual_rms_m_s2"] = t.residual_rms;
  }
  return j;
}

}  // namespace

json ToJson(const MultiPositionCalibration& cal) {
  json intervals = json::array();
  for (const StaticInterval& s : cal.intervals) {
    intervals.push_back({{"start_s", s.start_s},
                         {"end_s", s.end_s},
                         {"samples", s.last - s.first},
                         {"accel_mean_raw", Vec(s.accel_mean_raw)},
                         {"gravity_residual_m_s2", s.gravity_residual_m_s2},
                         {"gyro_residual_rad", Opt(s.gyro_residual_rad)}});
  }
  return {{"mode", "standard"},
          {"method", "Tedaldi, Pretto, Menegatti, ICRA 2014 (imu_tk)"},
          {"gravity_m_s2", cal.gravity_m_s2},
          {"threshold_multiple", cal.threshold_multiple},
          {"init_variance_norm", cal.init_variance_norm},
          {"distinct_orientations", cal.distinct_orientations},
          {"accelerometer", TedaldiJson(cal.accelerometer, cal.accel_unit(), "m/s2", false)},
          {"gyroscope", TedaldiJson(cal.gyroscope, cal.gyro_unit(), "rad/s", true)},
          {"intervals", intervals}};
}

json ToJson(const RunToRun& drift) {
  json differences = json::array();
  for (const RunDifference& d : drift.differences) {
    differences.push_back(
        {{"from_run", d.from_run},
         {"to_run", d.to_run},
         {"accelerometer",
          {{"bias", Vec(d.accel_bias)}, {"scale_factor", Vec(d.accel_scale_factor)}}},
         {"gyroscope", {{"bias", Vec(d.gyro_bias)}, {"scale_factor", Vec(d.gyro_scale_factor)}}}});
  }
  json accel = StatsJson(drift.accel_bias, "bias");
  accel.update(StatsJson(drift.accel_scale_factor, "scale_factor"));
  json gyro = StatsJson(drift.gyro_bias, "bias");
  if (drift.gyro_scale_factor) gyro.update(StatsJson(*drift.gyro_scale_factor, "scale_factor"));
  json flags = json::array();
  for (const RunFlag& f : drift.flags) {
    flags.push_back({{"run_id", f.run_id},
                     {"parameter", f.parameter},
                     {"axis", std::string(1, static_cast<char>('x' + f.axis))},
                     {"deviation", f.deviation},
                     {"tolerance", f.tolerance}});
  }
  return {{"runs", drift.run_ids},
          {"differences", differences},
          {"repeatability", {{"accelerometer", accel}, {"gyroscope", gyro}}},
          {"flags", flags}};
}

Result<RunParameters> RunParametersFromJson(const json& doc, const std::string& source) {
  if (!doc.is_object()) return Status::InvalidInput(source + ": not a JSON object");
  RunParameters run;
  run.run_id = doc.contains("run_id") && doc["run_id"].is_string()
                   ? doc["run_id"].get<std::string>()
                   : source;
  if (doc.contains("recorded_at") && !doc["recorded_at"].is_null()) {
    if (!doc["recorded_at"].is_string()) {
      return Status::InvalidInput(source + ": field recorded_at must be an RFC 3339 string");
    }
    Result<double> t = ParseRfc3339(doc["recorded_at"].get<std::string>());
    if (!t.ok()) return t.status().WithContext(source + ": field recorded_at");
    run.recorded_at_unix_s = *t;
  }
  for (auto [path, target] : {std::pair{"accelerometer.bias", &run.accel_bias},
                              std::pair{"accelerometer.scale_factor", &run.accel_scale_factor},
                              std::pair{"gyroscope.bias", &run.gyro_bias}}) {
    Result<Eigen::Vector3d> v = ReadVec(doc, path, source);
    if (!v.ok()) return v.status();
    *target = *v;
  }
  if (const json* sf = Find(doc, "gyroscope.scale_factor"); sf && !sf->is_null()) {
    Result<Eigen::Vector3d> v = ReadVec(doc, "gyroscope.scale_factor", source);
    if (!v.ok()) return v.status();
    run.gyro_scale_factor = *v;
  }
  if (doc.contains("temperature_c") && doc["temperature_c"].is_number()) {
    run.temperature_c = doc["temperature_c"].get<double>();
  }
  return run;
}

json RunParametersJson(const RunParameters& run) {
  return {{"accelerometer",
           {{"bias", Vec(run.accel_bias)}, {"scale_factor", Vec(run.accel_scale_factor)}}},
          {"gyroscope", {{"bias", Vec(run.gyro_bias)}, {"scale_factor", Vec(run.gyro_scale_factor)}}},
          {"temperature_c", Opt(run.temperature_c)}};
}

Result<SensorCorrections> CorrectionsFromJson(const json& doc, const std::string& source) {
  if (!doc.is_object()) return Status::InvalidInput(source + ": not a JSON object");
  Result<Correction> accel = ReadCorrection(doc, "accelerometer", source);
  if (!accel.ok()) return accel.status();
  Result<Correction> gyro = ReadCorrection(doc, "gyroscope", source);
  if (!gyro.ok()) return gyro.status();
  return SensorCorrections{*accel, *gyro};
}

}  // namespace imucal
