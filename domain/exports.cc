// Parameter files, imu.yaml and CSV.
#include "domain/exports.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <tuple>

#include "core/messages.h"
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

// The names of one IMU instance's parameters in a stack's file, 'x' where the axis
// letter goes, and the number its thermal and temperature parameters carry.
struct InstanceNames {
  std::string accel_offset, accel_scale, gyro_offset, accel_id, gyro_id;
  std::string n;  // PX4: the instance ("0"); ArduPilot: its IMU number ("1")
};

std::string Axis(std::string pattern, char axis) {
  pattern[pattern.find('x')] = axis;
  return pattern;
}

// PX4's thermal compensation (TemperatureCompensation.cpp): offset = X0 + X1 dT +
// X2 dT² + X3 dT³, dT = clamp(T, TMIN, TMAX) − TREF, subtracted from the reading
// before CAL_ACCn_xOFF. imucal corrects Δb(T) − Δb(T_cal), both clamped to the
// range: TREF = T_ref, Xk = c_k, X0 = −Δb(T_cal). TC_An_ID names the sensor
// (TemperatureCompensation::set_sensor_id matches it; none matching, none applied).
std::string Px4Thermal(const ThermalExport& t, const InstanceNames& names,
                       const ExportTarget& target, LineFormat line) {
  std::string out;
  for (int s = 0; s < 2; ++s) {
    const ThermalModel& m = t.model[s];
    const std::string p = s ? "TC_G" : "TC_A";
    out += line(p + "_ENABLE", "1", true);
    const std::string i = p + names.n + "_";
    if (const std::optional<std::uint32_t>& id = s ? target.gyro_id : target.accel_id) {
      out += line(i + "ID", std::to_string(static_cast<std::int32_t>(*id)), true);
    }
    out += line(i + "TREF", Number(m.reference_temperature_c), false);
    out += line(i + "TMIN", Number(m.temperature_range_c[0]), false);
    out += line(i + "TMAX", Number(m.temperature_range_c[1]), false);
    const Eigen::Vector3d at_calibration = m.Change(t.calibration_c[s]);
    for (int k = 0; k <= 3; ++k) {
      for (int a = 0; a < 3; ++a) {
        const double x = k == 0 ? -at_calibration[a] : k <= m.order ? m.coefficients[a][k - 1] : 0.0;
        out += line(i + "X" + std::to_string(k) + "_" + std::to_string(a), Number(x), false);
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
std::string ArduPilotThermal(const ThermalExport& t, const InstanceNames& names, LineFormat line) {
  constexpr double kReference_c = 35, kScale = 1e6;
  // One TMIN, TMAX per IMU: both models come from one thermal run, over one range.
  const ThermalModel& accel = t.model[0];
  const std::string tcal = "INS_TCAL" + names.n + "_";
  std::string out = line(tcal + "ENABLE", "1", true);
  out += line(tcal + "TMIN", Number(accel.temperature_range_c[0]), false);
  out += line(tcal + "TMAX", Number(accel.temperature_range_c[1]), false);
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
        out += line(tcal + (s ? "GYR" : "ACC") + std::to_string(j) + "_" + "XYZ"[a],
                    Number(aj * kScale), false);
      }
    }
  }
  return out;
}

// INS_ACCn_CALTEMP and INS_GYRn_CALTEMP where the sensor's run has a temperature:
// ArduPilot's temperature calibration corrects from them (P(T) − P(CALTEMP)), its
// own or this file's, and a stale one leaves its error.
std::string ArduPilotCalibrationTemperatures(const json& lookup, const InstanceNames& names,
                                             LineFormat line) {
  std::string out;
  for (const auto& [sensor, name] : {std::pair{"accelerometer", "ACC"}, std::pair{"gyroscope", "GYR"}}) {
    const json::json_pointer at("/sources/" + std::string(sensor) + "/temperature_c");
    if (lookup.contains(at) && lookup[at].is_number()) {
      out += line(std::string("INS_") + name + names.n + "_CALTEMP", Number(lookup[at].get<double>()),
                  false);
    }
  }
  return out;
}

// The EKF's noise parameters from the lookup's Allan run, each within its published
// range (the measured value and the range said where it is not), one skipped with
// its reason where a term is unresolved.
std::string EkfLines(const json& lookup, const EkfNoise& ekf, LineFormat line) {
  if (!lookup.contains("noise") || !lookup["noise"].is_object()) return "";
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

// EKF2 (src/modules/ekf2/EKF/covariance.cpp, Ekf::predictCovariance): the angle and
// velocity increments' variance sq(dt * noise), the biases' sq(dt * bias_p_noise),
// dt the filter's step; ranges from src/modules/ekf2/module.yaml.
const EkfNoise kPx4Ekf = {0.010,
                          "EKF2_PREDICT_US = 10000, the default",
                          {{"EKF2_GYR_NOISE", "Gyr", "random_walk", "rad/s", 0.0001, 0.1},
                           {"EKF2_ACC_NOISE", "Acc", "random_walk", "m/s^2", 0.01, 1.0},
                           {"EKF2_GYR_B_NOISE", "Gyr", "rate_random_walk", "rad/s^2", 0.0, 0.01},
                           {"EKF2_ACC_B_NOISE", "Acc", "rate_random_walk", "m/s^3", 0.0, 0.01}}};

// NavEKF3 (libraries/AP_NavEKF3/AP_NavEKF3_core.cpp, CovariancePrediction): the
// increments' variance sq(dt * _gyrNoise), the delta-angle bias's sq(sq(dt) *
// _gyroBiasProcessNoise) (the state is the rate bias times dt); dt the EKF step,
// whole IMU samples reaching EKF_TARGET_DT (12 ms): 5 of a 400 Hz loop. Ranges
// from AP_NavEKF3.cpp's parameter table.
const EkfNoise kArduPilotEkf = {
    0.0125,
    "five samples of a 400 Hz main loop, EKF_TARGET_DT 12 ms",
    {{"EK3_GYRO_P_NSE", "Gyr", "random_walk", "rad/s", 0.0001, 0.1},
     {"EK3_ACC_P_NSE", "Acc", "random_walk", "m/s^2", 0.01, 1.0},
     {"EK3_GBIAS_P_NSE", "Gyr", "rate_random_walk", "rad/s^2", 0.00001, 0.001},
     {"EK3_ABIAS_P_NSE", "Acc", "rate_random_walk", "m/s^3", 0.00001, 0.005}}};

// What both autopilots' files hold: the sensors' diagonal corrections and, when
// the lookup has them, the thermal models.
struct AutopilotParts {
  Diagonal accel, gyro;
  std::optional<ThermalExport> thermal;
};
Result<AutopilotParts> PartsOf(const json& lookup) {
  Result<Diagonal> a = DiagonalOf(lookup, "accelerometer");
  if (!a.ok()) return a.status();
  Result<Diagonal> g = DiagonalOf(lookup, "gyroscope");
  if (!g.ok()) return g.status();
  Result<std::optional<ThermalExport>> thermal = ThermalOf(lookup);
  if (!thermal.ok()) return thermal.status();
  return AutopilotParts{*a, *g, std::move(*thermal)};
}

// The comment lines both files open with: the device and its runs, how the stack
// (`stack`: its name and the code that applies them) applies the parameters, and
// what neither can hold.
std::string Opening(const json& lookup, const AutopilotParts& p, const InstanceNames& names,
                    const char* stack, const char* thermal_convention) {
  return Header(lookup, "#") + "# " + stack + ": corrected = (raw - " + names.accel_offset +
         ") * " + names.accel_scale + "; gyroscope raw - " + names.gyro_offset + ".\n" +
         (p.thermal ? thermal_convention : "") +
         "# Not representable: accelerometer misalignment up to " + Number(p.accel.dropped) +
         ", gyroscope scale and misalignment.\n";
}

// The sensors' device ids where given, then the offsets and scales.
std::string CorrectionLines(const AutopilotParts& p, const InstanceNames& names,
                            const ExportTarget& target, LineFormat line) {
  std::string out;
  if (target.accel_id) out += line(names.accel_id, std::to_string(*target.accel_id), true);
  if (target.gyro_id) out += line(names.gyro_id, std::to_string(*target.gyro_id), true);
  const struct {
    const std::string& pattern;
    const double* values;
  } rows[] = {{names.accel_offset, p.accel.offset},
              {names.accel_scale, p.accel.scale},
              {names.gyro_offset, p.gyro.offset}};
  for (const auto& r : rows) {
    for (int i = 0; i < 3; ++i) out += line(Axis(r.pattern, "XYZ"[i]), Number(r.values[i]), false);
  }
  return out;
}

// Said when the ids are not both given: `why` the stack needs them.
std::string MissingIds(const InstanceNames& names, const ExportTarget& target,
                       const std::string& why) {
  if (target.accel_id && target.gyro_id) return "";
  return "# " + names.accel_id + " and " + names.gyro_id + " not set: give the vehicle's device ids\n# " +
         why + ".\n";
}

// The length of v − from: PX4's test of whether a loaded value changed.
double Moved(const double* v, double from) {
  return std::sqrt(std::pow(v[0] - from, 2) + std::pow(v[1] - from, 2) + std::pow(v[2] - from, 2));
}

std::string Px4Line(const std::string& name, const std::string& value, bool integer) {
  return "1\t1\t" + name + "\t" + value + (integer ? "\t6\n" : "\t9\n");
}

std::string ArduPilotLine(const std::string& name, const std::string& value, bool) {
  return name + "," + value + "\n";
}

// QGroundControl's file: vehicle 1, component 1, name, value, type (6 int32, 9 float:
// Px4Line). PX4's Accelerometer::set_offset and set_scale (src/lib/sensor_calibration, since
// PR #16920, v1.12) take a loaded value only when it moves the one in use by more
// than 0.01 (vector length), and at boot that is (0, 0, 0) and (1, 1, 1): a smaller
// correction stays unapplied, which the file says. The gyroscope's first load is
// always taken.
Result<Exported> Px4File(const json& lookup, const ExportTarget& target) {
  Result<AutopilotParts> p = PartsOf(lookup);
  if (!p.ok()) return p.status();
  const std::string n = std::to_string(target.imu);
  const InstanceNames names = {"CAL_ACC" + n + "_xOFF", "CAL_ACC" + n + "_xSCALE",
                               "CAL_GYRO" + n + "_xOFF", "CAL_ACC" + n + "_ID",
                               "CAL_GYRO" + n + "_ID", n};
  std::string out = Opening(
      lookup, *p, names, "PX4 (src/lib/sensor_calibration)",
      "# Thermal (PX4 v1.12 and later, TemperatureCompensation.cpp): raw - (X0 + X1 dT + X2 dT^2\n"
      "# + X3 dT^3) before the offsets, dT = clamp(T, TMIN, TMAX) - TREF; X0 makes it zero at the\n"
      "# temperature the offsets were measured at.\n");
  out += MissingIds(names, target,
                    std::string("(PX4 applies a calibration only to the sensor whose id it names,\n"
                                "# FindCurrentCalibrationIndex, and will not arm without one") +
                        (p->thermal ? "; its thermal model likewise, by TC_A" + n + "_ID and TC_G" +
                                          n + "_ID)"
                                    : ")"));
  out += "# The first CAL_ACCn_ID that names a sensor is the one PX4 applies: clear any other\n"
         "# slot that names the same sensor.\n";
  if (!p->thermal) {
    out += "# TC_A_ENABLE and TC_G_ENABLE 0, for every IMU: these offsets are the whole bias at\n"
           "# the run's temperature, which a thermal calibration made on the vehicle (TC_G0_X0 is\n"
           "# its bias at TREF) would subtract a second time. A thermal run of the device exports\n"
           "# its model with the offsets instead. On a vehicle with several IMUs, this also turns\n"
           "# off the thermal models other files set: give every IMU one, or none.\n";
  }
  for (const auto& [what, moved, from] :
       {std::tuple{"offset", Moved(p->accel.offset, 0), "(0, 0, 0)"},
        std::tuple{"scale", Moved(p->accel.scale, 1), "(1, 1, 1)"}}) {
    if (moved <= 0.01) {
      out += std::string("# PX4 v1.12 and later (Accelerometer::set_") + what + ") load an " +
             "accelerometer " + what + "\n# only more than 0.01 (vector length) from the one in " +
             "use, " + from + " at boot: this one is\n# " + Number(moved) +
             " from it, so such a vehicle does not apply it.\n";
    }
  }
  out += "# Reboot after loading if TC_A_ENABLE or TC_G_ENABLE changed: they take effect at boot;\n"
         "# the others when loaded.\n#\n# Vehicle-Id\tComponent-Id\tName\tValue\tType\n";
  out += CorrectionLines(*p, names, target, Px4Line);
  if (p->thermal) {
    out += Px4Thermal(*p->thermal, names, target, Px4Line);
  } else {
    out += Px4Line("TC_A_ENABLE", "0", true) + Px4Line("TC_G_ENABLE", "0", true);
  }
  out += EkfLines(lookup, kPx4Ekf, Px4Line);
  return Exported{out, "text/plain; charset=utf-8"};
}

// Mission Planner's file: NAME,VALUE (ArduPilotLine). The first IMU's names carry no number
// (INS_ACCOFFS_X, INS_ACC_ID), the second's and third's do (INS_ACC2OFFS_X); the
// temperatures and thermal calibration are numbered from 1 for all
// (AP_InertialSensor.cpp, var_info).
Result<Exported> ArduPilotFile(const json& lookup, const ExportTarget& target) {
  Result<AutopilotParts> p = PartsOf(lookup);
  if (!p.ok()) return p.status();
  const std::string k = target.imu == 0 ? "" : std::to_string(target.imu + 1);
  const InstanceNames names = {"INS_ACC" + k + "OFFS_x", "INS_ACC" + k + "SCAL_x",
                               "INS_GYR" + k + "OFFS_x",
                               "INS_ACC" + k + "_ID", "INS_GYR" + k + "_ID",
                               std::to_string(target.imu + 1)};
  std::string out = Opening(
      lookup, *p, names, "ArduPilot (AP_InertialSensor_Backend)",
      "# Thermal (ArduPilot 4.1 and later, AP_InertialSensor_tempcal with its fixed 35 C\n"
      "# reference): raw - P(clamp(T) - 35) + P(clamp(INS_ACCn_CALTEMP) - 35) before the offsets,\n"
      "# P(d) = (c1 + (c2 + c3 d) d) d * 1e-6.\n");
  out += MissingIds(names, target,
                    "(ArduPilot will not arm, \"3D Accel calibration needed\", while " +
                        names.accel_id + "\n# does not name the sensor: register_accel)");
  out += "# INS_GYR_CAL 1 (the default) measures the gyroscope offsets again at every boot and\n"
         "# replaces " + names.gyro_offset + " and INS_GYR" + names.n +
         "_CALTEMP; set INS_GYR_CAL 0 to keep this file's.\n";
  std::vector<std::string> reboot;
  if (target.accel_id || target.gyro_id) reboot.push_back("the ids are compared with the sensors at boot");
  if (p->thermal) reboot.push_back("INS_TCAL" + names.n + "_ENABLE takes effect at boot");
  out += reboot.empty() ? "# No reboot needed: these take effect when loaded.\n"
                        : "# Reboot after loading: " + reboot[0] +
                              (reboot.size() > 1 ? "; " + reboot[1] : "") + ".\n";
  out += CorrectionLines(*p, names, target, ArduPilotLine);
  if (p->thermal) out += ArduPilotThermal(*p->thermal, names, ArduPilotLine);
  out += ArduPilotCalibrationTemperatures(lookup, names, ArduPilotLine);
  out += EkfLines(lookup, kArduPilotEkf, ArduPilotLine);
  return Exported{out, "text/plain; charset=utf-8"};
}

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

Status SetExportTarget(ExportTarget* target, std::string_view field, std::string_view text) {
  const bool imu = field == "imu";
  const std::uint32_t max = imu ? 2 : 0xFFFFFF;
  std::uint32_t v = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || v > max) {
    return Status::InvalidInput(
        text::Quote(text) + " is not a whole number from 0 to " + std::to_string(max) + " (" +
        (imu ? "the IMU instance, 0 the first"
             : std::string("the ") + (field == "accel_id" ? "accelerometer" : "gyroscope") +
                   "'s device id, as the vehicle reports it") +
        ")");
  }
  if (imu) {
    target->imu = static_cast<int>(v);
  } else {
    (field == "accel_id" ? target->accel_id : target->gyro_id) = v;
  }
  return Status::Ok();
}

Result<Exported> ExportLookup(const json& lookup, ExportFormat format, const ExportTarget& target) {
  switch (format) {
    case ExportFormat::kPx4: return Px4File(lookup, target);
    case ExportFormat::kArduPilot: return ArduPilotFile(lookup, target);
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
