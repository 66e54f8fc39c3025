// Parameter files, imu.yaml and CSV.
#include "domain/exports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "domain/rfc3339.h"
#include "domain/thermal_json.h"

namespace imucal {
namespace {

using nlohmann::json;

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// A number YAML 1.1 reads as a float (its float pattern needs a '.': "1e-05" would
// be a string to PyYAML, which Kalibr uses): "1.0e-05", "200.0".
std::string YamlFloat(double v) {
  std::string s = Number(v);
  if (s.find('.') != std::string::npos || !std::isfinite(v)) return s;
  const std::size_t e = s.find('e');
  return e == std::string::npos ? s + ".0" : s.insert(e, ".0");
}

// The run that supplies a part of the lookup ("accelerometer", "noise", ...), as
// refusals name it: "run 3, six_position, released", or "..., its latest accepted;
// none is released".
std::string RunOf(const json& lookup, const char* part) {
  const json::json_pointer at("/sources/" + std::string(part));
  if (!lookup.contains(at) || !lookup[at].is_object()) return "run";
  const json& source = lookup[at];
  return "run " + source.value("run_id", "?") + ", " + source.value("kind", "?") +
         (source.value("source", "") == "released" ? ", released"
                                                    : ", its latest accepted; none is released");
}

// How a refusal ends: what the device should have instead, and how to serve it.
std::string ReleaseOr(const json& lookup, const std::string& instead) {
  return "release a run of the device that has it (POST /v1/devices/" +
         lookup.value("device", std::string("{serial}")) +
         "/runs/{run_id}/release, an admin key), or upload " + instead;
}

// The diagonal scale and offset of a sensor's correction x = C (raw − offset), and
// the largest off-diagonal term of C, which the autopilots cannot hold.
struct Diagonal {
  double scale[3], offset[3];
  double dropped = 0;
};
Result<Diagonal> DiagonalOf(const json& lookup, const char* what) {
  const json& sensor = lookup[what];
  const json& c = sensor["correction"];
  const std::string unit = sensor.value("unit", "");
  if (unit == "counts") {
    return Status::InvalidInput(std::string("the ") + what + " calibration (" + RunOf(lookup, what) +
                                ") is in ADC counts, and autopilots apply offsets in SI units: " +
                                ReleaseOr(lookup, "one computed from readings in SI units"));
  }
  Diagonal d;
  for (int i = 0; i < 3; ++i) {
    d.scale[i] = c["matrix"][i][i].get<double>();
    d.offset[i] = c["offset"][i].get<double>();
    for (int j = 0; j < 3; ++j) {
      if (i != j) d.dropped = std::max(d.dropped, std::abs(c["matrix"][i][j].get<double>()));
    }
  }
  return d;
}

std::string Header(const json& lookup, const char* comment) {
  std::string h = std::string(comment) + " imucal calibration of device " +
                  lookup.value("device", std::string("?"));
  if (lookup.contains("sources")) {
    for (const auto& [part, s] : lookup["sources"].items()) {
      h += std::string("; ") + part + " from run " + s.value("run_id", "?") + " (" +
           s.value("kind", "?") + ")";
    }
  }
  return h + "\n";
}

// The thermal models of a lookup for an autopilot's compensation, with the
// temperatures at which the biases it serves were measured: [0] accelerometer,
// [1] gyroscope.
struct ThermalExport {
  ThermalModel model[2];
  double calibration_c[2];
};

// nullopt when the lookup has no thermal model. Errors (kInvalidInput): an order
// above 3 (neither autopilot holds it; the model is not truncated), a bias whose
// run has no temperature (the correction is relative to it).
Result<std::optional<ThermalExport>> ThermalOf(const json& lookup) {
  if (!lookup.contains("thermal") || !lookup["thermal"].is_object()) return std::optional<ThermalExport>();
  ThermalExport t;
  const json& models = lookup["thermal"];
  const json sources = lookup.contains("sources") ? lookup["sources"] : json::object();
  for (int s = 0; s < 2; ++s) {
    const char* sensor = s ? "gyroscope" : "accelerometer";
    Result<ThermalModel> m = ThermalModelFromJson(models.contains(sensor) ? models[sensor] : json());
    if (!m.ok()) return m.status();
    if (m->order > 3) {
      return Status::InvalidInput("the " + std::string(sensor) + "'s thermal model (" +
                                  RunOf(lookup, "thermal") + ") is of order " +
                                  std::to_string(m->order) + "; PX4 and ArduPilot correct with "
                                  "polynomials of order 3 at most, and imucal does not truncate "
                                  "a model: " +
                                  ReleaseOr(lookup, "the warm-up again with order=1, 2 or 3"));
    }
    const json source = sources.is_object() && sources.contains(sensor) && sources[sensor].is_object()
                            ? sources[sensor]
                            : json::object();
    if (!source.contains("temperature_c") || !source["temperature_c"].is_number()) {
      return Status::InvalidInput(
          "the thermal model corrects from the temperature at which the " + std::string(sensor) +
          "'s biases were measured, and their run (" + RunOf(lookup, sensor) + ") has none: " +
          ReleaseOr(lookup, "its files again with their Temperature column"));
    }
    t.model[s] = std::move(m.value());
    t.calibration_c[s] = source["temperature_c"].get<double>();
  }
  return std::optional<ThermalExport>(std::move(t));
}

// The largest of a noise term (random_walk, rate_random_walk) over a sensor's
// three axes ("Acc", "Gyr") in the lookup's Allan part, or the first axis that did
// not resolve it.
struct LargestTerm {
  std::optional<double> value;
  std::string unresolved;  // "Acc_Z"
};
LargestTerm LargestOf(const json& lookup, const char* sensor, const char* term) {
  double largest = 0;
  for (const char* axis : {"_X", "_Y", "_Z"}) {
    const std::string channel = std::string(sensor) + axis;
    const json::json_pointer at("/noise/channels/" + channel + "/" + term);
    if (!lookup.contains(at) || !lookup[at].is_number()) return {std::nullopt, channel};
    largest = std::max(largest, lookup[at].get<double>());
  }
  return {largest, ""};
}

// An EKF's noise parameter: the filter adds (dt p)² to an increment's variance
// each step, so p = (continuous-time density)/√dt (docs/method.md#ekf-noise).
struct EkfParameter {
  const char* name;
  const char* sensor;  // "Acc", "Gyr"
  const char* term;    // random_walk: p from N; rate_random_walk: from K
  const char* unit;    // the parameter's
  double min, max;     // its published range
};
struct EkfNoise {
  double dt_s;       // the filter's step
  const char* step;  // what sets it, for the comment
  EkfParameter parameters[4];
};

// How a parameter file writes one parameter.
using LineFormat = std::string (*)(const std::string& name, const std::string& value, bool integer);

// PX4's thermal compensation (TemperatureCompensation.cpp): offset = X0 + X1 dT +
// X2 dT² + X3 dT³, dT = clamp(T, TMIN, TMAX) − TREF, subtracted from the reading
// before CAL_ACC0_xOFF. imucal corrects Δb(T) − Δb(T_cal), both clamped to the
// range: TREF = T_ref, Xk = c_k, X0 = −Δb(T_cal).
std::string Px4Thermal(const ThermalExport& t, LineFormat line) {
  std::string out;
  for (int s = 0; s < 2; ++s) {
    const ThermalModel& m = t.model[s];
    const std::string p = s ? "TC_G" : "TC_A";
    out += line(p + "_ENABLE", "1", true);
    out += line(p + "0_TREF", Number(m.reference_temperature_c), false);
    out += line(p + "0_TMIN", Number(m.temperature_range_c[0]), false);
    out += line(p + "0_TMAX", Number(m.temperature_range_c[1]), false);
    const Eigen::Vector3d at_calibration = m.Change(t.calibration_c[s]);
    for (int k = 0; k <= 3; ++k) {
      for (int a = 0; a < 3; ++a) {
        const double x = k == 0 ? -at_calibration[a] : k <= m.order ? m.coefficients[a][k - 1] : 0.0;
        out += line(p + "0_X" + std::to_string(k) + "_" + std::to_string(a), Number(x), false);
      }
    }
  }
  return out;
}

// ArduPilot's (AP_InertialSensor_tempcal.cpp, the form with a fixed reference of
// 35 °C): v −= P(clamp(T) − 35); v += P(clamp(T_cal) − 35), P(d) = (c1 + (c2 +
// c3 d) d) d · 1e-6, T and T_cal clamped to [TMIN, TMAX], before the offsets. The
// polynomial about T_ref re-centred on 35 °C: a_j = Σ_{k≥j} c_k C(k, j) (35 −
// T_ref)^(k−j); its constant cancels in the difference.
std::string ArduPilotThermal(const ThermalExport& t, LineFormat line) {
  constexpr double kReference_c = 35, kScale = 1e6;
  // One TMIN, TMAX per IMU: both models come from one thermal run, over one range.
  const ThermalModel& accel = t.model[0];
  std::string out = line("INS_TCAL1_ENABLE", "1", true);
  out += line("INS_TCAL1_TMIN", Number(accel.temperature_range_c[0]), false);
  out += line("INS_TCAL1_TMAX", Number(accel.temperature_range_c[1]), false);
  for (int s = 0; s < 2; ++s) {
    const ThermalModel& m = t.model[s];
    const double e = kReference_c - m.reference_temperature_c;
    for (int j = 1; j <= 3; ++j) {
      for (int a = 0; a < 3; ++a) {
        double aj = 0, binomial = 1;  // C(k, j), from k = j
        for (int k = j; k <= m.order; ++k) {
          aj += m.coefficients[a][k - 1] * binomial * std::pow(e, k - j);
          binomial = binomial * (k + 1) / (k + 1 - j);
        }
        out += line(std::string("INS_TCAL1_") + (s ? "GYR" : "ACC") + std::to_string(j) + "_" +
                        "XYZ"[a],
                    Number(aj * kScale), false);
      }
    }
  }
  out += line("INS_ACC1_CALTEMP", Number(t.calibration_c[0]), false);
  out += line("INS_GYR1_CALTEMP", Number(t.calibration_c[1]), false);
  return out;
}

// An autopilot's parameter file: the accelerometer's offsets and scales and the
// gyroscope's offsets, one `line` each, after the comment lines; the thermal
// compensation after them when the lookup has a thermal model.
struct AutopilotFormat {
  const char* convention;  // comment: how the autopilot applies the parameters
  const char* accel_offset;  // names with 'x' where the axis letter goes
  const char* accel_scale;
  const char* gyro_offset;
  const char* trailer;  // comment lines after the convention
  LineFormat line;
  const char* thermal_convention;  // comment before the thermal parameters
  std::string (*thermal)(const ThermalExport& t, LineFormat line);
  // Without a thermal model: the temperatures the offsets were measured at, where
  // the autopilot keeps them (nullptr: it does not).
  std::string (*calibration_temperatures)(const json& lookup, LineFormat line);
  EkfNoise ekf;  // set when the lookup has an Allan run
};

// INS_ACC1_CALTEMP and INS_GYR1_CALTEMP where the sensor's run has a temperature: a
// vehicle running ArduPilot's own temperature calibration corrects from them, and a
// stale one leaves its error (AP_InertialSensor_tempcal: P(T) - P(CALTEMP)).
std::string ArduPilotCalibrationTemperatures(const json& lookup, LineFormat line) {
  std::string out;
  for (const auto& [sensor, name] : {std::pair{"accelerometer", "INS_ACC1_CALTEMP"},
                                     std::pair{"gyroscope", "INS_GYR1_CALTEMP"}}) {
    const json::json_pointer at("/sources/" + std::string(sensor) + "/temperature_c");
    if (lookup.contains(at) && lookup[at].is_number()) {
      out += line(name, Number(lookup[at].get<double>()), false);
    }
  }
  return out;
}

// The EKF's noise parameters from the lookup's Allan run, each within its published
// range (the measured value and the range said where it is not), one skipped with
// its reason where a term is unresolved.
std::string EkfLines(const json& lookup, const EkfNoise& ekf, LineFormat line) {
  std::string out = "# EKF noise from the Allan run (" + RunOf(lookup, "noise") +
                    "): the largest axis's term over sqrt(dt),\n# dt = " + Number(ekf.dt_s) +
                    " s (" + ekf.step + "); for another step multiply by sqrt(" +
                    Number(ekf.dt_s) + " s / dt).\n";
  for (const EkfParameter& p : ekf.parameters) {
    const LargestTerm term = LargestOf(lookup, p.sensor, p.term);
    if (!term.value) {
      out += std::string("# ") + p.name + " not set: the Allan run did not resolve " + p.term +
             " of " + term.unresolved + "\n";
      continue;
    }
    const double measured = *term.value / std::sqrt(ekf.dt_s);
    const double value = std::clamp(measured, p.min, p.max);
    if (value != measured) {
      out += std::string("# ") + p.name + ": measured " + Number(measured) + " " + p.unit +
             ", outside its range " + Number(p.min) + " to " + Number(p.max) + ": set to " +
             Number(value) + "\n";
    }
    out += line(p.name, Number(value), false);
  }
  return out;
}

Result<Exported> Autopilot(const json& lookup, const AutopilotFormat& f) {
  Result<Diagonal> a = DiagonalOf(lookup, "accelerometer");
  if (!a.ok()) return a.status();
  Result<Diagonal> g = DiagonalOf(lookup, "gyroscope");
  if (!g.ok()) return g.status();
  Result<std::optional<ThermalExport>> thermal = ThermalOf(lookup);
  if (!thermal.ok()) return thermal.status();
  std::string out = Header(lookup, "#") + f.convention +
                    (*thermal ? f.thermal_convention : "") +
                    "# Not representable: accelerometer misalignment up to " +
                    Number(a->dropped) + ", gyroscope scale and misalignment.\n" + f.trailer;
  const auto name = [](const char* pattern, char axis) {
    std::string n = pattern;
    n[n.find('x')] = axis;
    return n;
  };
  const struct {
    const char* pattern;
    const double* values;
  } rows[] = {{f.accel_offset, a->offset}, {f.accel_scale, a->scale}, {f.gyro_offset, g->offset}};
  for (const auto& r : rows) {
    for (int i = 0; i < 3; ++i) out += f.line(name(r.pattern, "XYZ"[i]), Number(r.values[i]), false);
  }
  if (*thermal) {
    out += f.thermal(**thermal, f.line);
  } else if (f.calibration_temperatures) {
    out += f.calibration_temperatures(lookup, f.line);
  }
  if (lookup.contains("noise") && lookup["noise"].is_object()) out += EkfLines(lookup, f.ekf, f.line);
  return Exported{out, "text/plain; charset=utf-8"};
}

// QGroundControl's file: vehicle 1, component 1, name, value, type (6 int32, 9 float).
const AutopilotFormat kPx4 = {
    "# corrected = (raw - CAL_ACC0_xOFF) * CAL_ACC0_xSCALE; gyroscope raw - CAL_GYRO0_xOFF.\n",
    "CAL_ACC0_xOFF", "CAL_ACC0_xSCALE", "CAL_GYRO0_xOFF",
    "# Set CAL_ACC0_ID and CAL_GYRO0_ID (and TC_A0_ID, TC_G0_ID) to the sensors' device ids\n"
    "# before loading.\n#\n# Vehicle-Id\tComponent-Id\tName\tValue\tType\n",
    [](const std::string& n, const std::string& v, bool integer) {
      return "1\t1\t" + n + "\t" + v + (integer ? "\t6\n" : "\t9\n");
    },
    "# Thermal (PX4 v1.12 and later, TemperatureCompensation.cpp): raw - (X0 + X1 dT + X2 dT^2\n"
    "# + X3 dT^3) before the offsets, dT = clamp(T, TMIN, TMAX) - TREF; X0 makes it zero at the\n"
    "# temperature the offsets were measured at.\n",
    Px4Thermal,
    nullptr,
    // EKF2 (src/modules/ekf2/EKF/covariance.cpp, Ekf::predictCovariance): the angle and
    // velocity increments' variance sq(dt * noise), the biases' sq(dt * bias_p_noise),
    // dt the filter's step; ranges from src/modules/ekf2/module.yaml.
    {0.010,
     "EKF2_PREDICT_US = 10000, the default",
     {{"EKF2_GYR_NOISE", "Gyr", "random_walk", "rad/s", 0.0001, 0.1},
      {"EKF2_ACC_NOISE", "Acc", "random_walk", "m/s^2", 0.01, 1.0},
      {"EKF2_GYR_B_NOISE", "Gyr", "rate_random_walk", "rad/s^2", 0.0, 0.01},
      {"EKF2_ACC_B_NOISE", "Acc", "rate_random_walk", "m/s^3", 0.0, 0.01}}}};

// Mission Planner's file: NAME,VALUE.
const AutopilotFormat kArduPilot = {
    "# corrected = (raw - INS_ACCOFFS) * INS_ACCSCAL; gyroscope raw - INS_GYROFFS.\n",
    "INS_ACCOFFS_x", "INS_ACCSCAL_x", "INS_GYROFFS_x", "",
    [](const std::string& n, const std::string& v, bool) { return n + "," + v + "\n"; },
    "# Thermal (ArduPilot 4.1 and later, AP_InertialSensor_tempcal with its fixed 35 C\n"
    "# reference): raw - P(clamp(T) - 35) + P(clamp(INS_ACCn_CALTEMP) - 35) before the offsets,\n"
    "# P(d) = (c1 + (c2 + c3 d) d) d * 1e-6.\n",
    ArduPilotThermal,
    ArduPilotCalibrationTemperatures,
    // NavEKF3 (libraries/AP_NavEKF3/AP_NavEKF3_core.cpp, CovariancePrediction): the
    // increments' variance sq(dt * _gyrNoise), the delta-angle bias's sq(sq(dt) *
    // _gyroBiasProcessNoise) (the state is the rate bias times dt); dt the EKF step,
    // whole IMU samples reaching EKF_TARGET_DT (12 ms): 5 of a 400 Hz loop. Ranges
    // from AP_NavEKF3.cpp's parameter table.
    {0.0125,
     "five samples of a 400 Hz main loop, EKF_TARGET_DT 12 ms",
     {{"EK3_GYRO_P_NSE", "Gyr", "random_walk", "rad/s", 0.0001, 0.1},
      {"EK3_ACC_P_NSE", "Acc", "random_walk", "m/s^2", 0.01, 1.0},
      {"EK3_GBIAS_P_NSE", "Gyr", "rate_random_walk", "rad/s^2", 0.00001, 0.001},
      {"EK3_ABIAS_P_NSE", "Acc", "rate_random_walk", "m/s^3", 0.00001, 0.005}}}};

// The largest of a term over a sensor's three axes (Kalibr takes one value per
// sensor); an unresolved axis is an error that says which run it is and what fixes it.
Result<double> Largest(const json& lookup, const char* sensor, const char* term) {
  const LargestTerm largest = LargestOf(lookup, sensor, term);
  if (largest.value) return *largest.value;
  return Status::InvalidInput(
      "the device's current Allan run (" + RunOf(lookup, "noise") + ") did not resolve " +
      std::string(term) + " of " + largest.unresolved + " (its channels." + largest.unresolved +
      ".noise_terms." + term + " says why), which Kalibr needs: " +
      ReleaseOr(lookup, "a longer static recording as kind allan"));
}

Result<Exported> Kalibr(const json& lookup) {
  const json& noise = lookup["noise"];
  if (!noise.is_object()) {
    return Status::InvalidInput(
        "the device has no accepted Allan run: Kalibr's imu.yaml needs the noise densities and "
        "random walks. Upload a static recording of an hour or more as kind allan (POST /v1/devices/" +
        lookup.value("device", std::string("{serial}")) + "/runs with kind=allan)");
  }
  const struct {
    const char* key;
    const char* sensor;
    const char* term;
    const char* comment;
  } rows[] = {
      {"accelerometer_noise_density", "Acc", "random_walk", "m/s^2/sqrt(Hz)"},
      {"accelerometer_random_walk", "Acc", "rate_random_walk", "m/s^3/sqrt(Hz)"},
      {"gyroscope_noise_density", "Gyr", "random_walk", "rad/s/sqrt(Hz)"},
      {"gyroscope_random_walk", "Gyr", "rate_random_walk", "rad/s^2/sqrt(Hz)"},
  };
  std::string out = Header(lookup, "#");
  out += "# From the Allan deviation (continuous-time values, the largest axis of each sensor).\n";
  for (const auto& r : rows) {
    Result<double> v = Largest(lookup, r.sensor, r.term);
    if (!v.ok()) return v.status();
    out += std::string(r.key) + ": " + YamlFloat(*v) + "  # " + r.comment + "\n";
  }
  out += "rostopic: /imu0\n";
  out += "update_rate: " + YamlFloat(noise["update_rate_hz"].get<double>()) + "  # Hz\n";
  return Exported{out, "application/yaml"};
}

// RFC 4180: a field with a comma, a quote or a line break is quoted, quotes
// doubled. Text from clients that a spreadsheet would run as a formula (starting
// with = + - @, a tab or a CR) is prefixed with ' (OWASP, CSV injection).
std::string Field(const std::string& text) {
  std::string v;
  if (!text.empty() && std::string_view("=+-@\t\r").find(text[0]) != std::string_view::npos) {
    v = "'";
  }
  v += text;
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

Result<ExportFormat> ParseExportFormat(std::string_view name) {
  if (name == "json") return ExportFormat::kJson;
  if (name == "px4") return ExportFormat::kPx4;
  if (name == "ardupilot") return ExportFormat::kArduPilot;
  if (name == "kalibr") return ExportFormat::kKalibr;
  if (name == "csv") return ExportFormat::kCsv;
  return Status::InvalidInput("format '" + std::string(name) +
                              "' is not one of json, px4, ardupilot, kalibr, csv");
}

std::string_view Name(ExportFormat format) {
  switch (format) {
    case ExportFormat::kJson: return "json";
    case ExportFormat::kPx4: return "px4";
    case ExportFormat::kArduPilot: return "ardupilot";
    case ExportFormat::kKalibr: return "kalibr";
    case ExportFormat::kCsv: break;
  }
  return "csv";
}

std::string DownloadName(const std::string& serial, ExportFormat format) {
  switch (format) {
    case ExportFormat::kPx4: return serial + ".params";
    case ExportFormat::kArduPilot: return serial + ".parm";
    case ExportFormat::kKalibr: return serial + "-imu.yaml";
    case ExportFormat::kCsv: return serial + "-history.csv";
    case ExportFormat::kJson: break;
  }
  return "";
}

json NoiseSummary(const json& allan) {
  json channels = json::object();
  for (const auto& [channel, c] : allan["channels"].items()) {
    json terms = json::object();
    for (const auto& [name, t] : c["noise_terms"].items()) {
      terms[name] = t["resolved"].get<bool>() ? t["value"] : json(nullptr);
    }
    terms["unit"] = c["unit"];
    channels[channel] = terms;
  }
  return {{"update_rate_hz", 1 / allan["tau0_s"].get<double>()}, {"channels", channels}};
}

Result<Exported> ExportLookup(const json& lookup, ExportFormat format) {
  switch (format) {
    case ExportFormat::kPx4: return Autopilot(lookup, kPx4);
    case ExportFormat::kArduPilot: return Autopilot(lookup, kArduPilot);
    case ExportFormat::kKalibr: return Kalibr(lookup);
    case ExportFormat::kJson:
    case ExportFormat::kCsv: break;
  }
  return Status::InvalidInput("ExportLookup: json and csv are not parameter files");
}

std::string HistoryCsv(const std::vector<StoredRun>& runs) {
  std::string out = "run_id,kind,recorded_at,uploaded_at,status,released,mode";
  for (const char* p : {"accel_bias", "accel_scale_factor", "gyro_bias", "gyro_scale_factor"}) {
    for (const char* a : {"_x", "_y", "_z"}) out += std::string(",") + p + a;
  }
  out += ",reject_reason,operator,rig,notes\r\n";
  for (const StoredRun& r : runs) {
    const json doc = json::parse(r.calibration_json, nullptr, false);
    out += std::to_string(r.run_id) + "," + Field(r.kind) + "," +
           FormatRfc3339(r.recorded_at_unix_s) + "," + FormatRfc3339(r.uploaded_at_unix_s) + "," +
           (r.accepted ? "accepted" : "rejected") + "," + (r.released ? "true" : "false") + "," +
           Field(r.mode);
    for (const char* sensor : {"accelerometer", "gyroscope"}) {
      for (const char* p : {"bias", "scale_factor"}) {
        const json* v = doc.is_object() && doc.contains(sensor) && doc[sensor].is_object() &&
                                doc[sensor].contains(p) && doc[sensor][p].is_array()
                            ? &doc[sensor][p]
                            : nullptr;
        for (int i = 0; i < 3; ++i) {
          out += ",";
          if (v && (*v)[i].is_number()) out += Number((*v)[i].get<double>());
        }
      }
    }
    const std::string reason = r.reject_reason.value_or("");
    for (const std::string* text : {&reason, &r.operator_name, &r.rig, &r.notes}) {
      out += ",";
      out += Field(*text);
    }
    out += "\r\n";
  }
  return out;
}

}  // namespace imucal
