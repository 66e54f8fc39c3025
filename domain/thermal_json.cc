// Thermal calibrations to JSON, and the stored model back.
#include "domain/thermal_json.h"

#include "domain/eigen_json.h"

namespace imucal {
namespace {

using nlohmann::json;
using json_of::Vec;

json PerAxis(const std::array<std::vector<double>, 3>& v) { return json::array({v[0], v[1], v[2]}); }

}  // namespace

json ThermalModelJson(const ThermalModel& m, const char* unit) {
  return {{"order", m.order},
          {"reference_temperature_c", m.reference_temperature_c},
          {"temperature_range_c", {m.temperature_range_c[0], m.temperature_range_c[1]}},
          {"coefficients", PerAxis(m.coefficients)},
          {"coefficient_std_errors", PerAxis(m.coefficient_std_errors)},
          {"residual_rms", Vec(m.residual_rms)},
          {"unit", unit},
          {"random_walk_included", m.random_walk_included}};
}

Result<ThermalModel> ThermalModelFromJson(const json& j) {
  const auto bad = [](const std::string& field) {
    return Status::Malformed("the thermal model's " + field + " is missing or not valid");
  };
  if (!j.is_object()) return bad("object");
  ThermalModel m;
  if (!j.contains("order") || !j["order"].is_number_integer()) return bad("order");
  m.order = j["order"].get<int>();
  if (m.order < 1 || m.order > 5) return bad("order");
  if (!j.contains("reference_temperature_c") || !j["reference_temperature_c"].is_number()) {
    return bad("reference_temperature_c");
  }
  m.reference_temperature_c = j["reference_temperature_c"].get<double>();
  const json& range = j.value("temperature_range_c", json());
  if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number()) {
    return bad("temperature_range_c");
  }
  m.temperature_range_c = {range[0].get<double>(), range[1].get<double>()};
  for (const char* field : {"coefficients", "coefficient_std_errors"}) {
    const json& axes = j.value(field, json());
    if (!axes.is_array() || axes.size() != 3) return bad(field);
    for (int a = 0; a < 3; ++a) {
      if (!axes[a].is_array() || static_cast<int>(axes[a].size()) != m.order) return bad(field);
      for (const json& c : axes[a]) {
        if (!c.is_number()) return bad(field);
      }
      (std::string(field) == "coefficients" ? m.coefficients : m.coefficient_std_errors)[a] =
          axes[a].get<std::vector<double>>();
    }
  }
  return m;
}

json ToJson(const ThermalCalibration& c) {
  json bins = json::array();
  for (const ThermalBin& b : c.bins) {
    bins.push_back({{"temperature_c", b.temperature_c},
                    {"accel_m_s2", Vec(b.accel_mean)},
                    {"gyro_rad_s", Vec(b.gyro_mean)},
                    {"samples", b.samples}});
  }
  return {{"accelerometer", {{"thermal", ThermalModelJson(c.accelerometer, "m/s2")}}},
          {"gyroscope", {{"thermal", ThermalModelJson(c.gyroscope, "rad/s")}}},
          {"order_criterion", c.order_criterion},
          {"bin_width_c", c.bin_width_c},
          {"smoothing_s", c.smoothing_s},
          {"temperature_lag_s", c.temperature_lag_s},
          {"lag_source", c.lag_source},
          {"max_rate_c_per_min", c.max_rate_c_per_min},
          {"duration_s", c.duration_s},
          {"gravity_direction", Vec(c.gravity_direction)},
          {"bins", bins}};
}

}  // namespace imucal
