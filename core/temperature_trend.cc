// Straight lines across runs, and the spread a thermal model explains.
#include "core/temperature_trend.h"

#include <algorithm>
#include <cmath>

namespace imucal {
namespace {

// Fits p_i = p̄ + s (T_i − T̄) per axis by least squares.
TemperatureLine FitLine(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p) {
  const double n = static_cast<double>(t.size());
  double t_mean = 0;
  Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    t_mean += t[i] / n;
    p_mean += p[i] / n;
  }
  double stt = 0;
  Eigen::Vector3d stp = Eigen::Vector3d::Zero(), spp = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double dt = t[i] - t_mean;
    const Eigen::Vector3d dp = p[i] - p_mean;
    stt += dt * dt;
    stp += dt * dp;
    spp += dp.cwiseProduct(dp);
  }
  TemperatureLine line;
  line.at_mean_temperature = p_mean;
  line.slope_per_c = stp / stt;
  for (int a = 0; a < 3; ++a) {
    const double residual = std::max(0.0, spp[a] - line.slope_per_c[a] * stp[a]);
    line.slope_std_error[a] = std::sqrt(residual / (n - 2) / stt);
    line.explained_fraction[a] = spp[a] > 0 ? 1 - residual / spp[a] : 0;
  }
  return line;
}

// The sum of squares about the mean, per axis.
Eigen::Vector3d SumOfSquares(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), ss = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : v) mean += x / static_cast<double>(v.size());
  for (const Eigen::Vector3d& x : v) ss += (x - mean).cwiseProduct(x - mean);
  return ss;
}

}  // namespace

Result<TemperatureTrend> FitTemperatureTrend(const std::vector<RunParameters>& runs) {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> accel_bias, accel_scale, gyro_bias;
  for (const RunParameters& r : runs) {
    if (!r.temperature_c) continue;
    t.push_back(*r.temperature_c);
    accel_bias.push_back(r.accel_bias);
    accel_scale.push_back(r.accel_scale_factor);
    gyro_bias.push_back(r.gyro_bias);
  }
  std::vector<double> distinct = t;
  std::sort(distinct.begin(), distinct.end());
  std::size_t temperatures = distinct.empty() ? 0 : 1;
  for (std::size_t i = 1, last = 0; i < distinct.size(); ++i) {
    if (distinct[i] - distinct[last] >= 1) {
      ++temperatures;
      last = i;
    }
  }
  if (temperatures < 3) {
    return Status::InvalidInput(
        std::to_string(t.size()) + " of the device's " + std::to_string(runs.size()) +
        " runs have a temperature, at " + std::to_string(temperatures) +
        " temperature(s) 1 °C or more apart: a trend across runs needs three (record the "
        "six-position files with their Temperature column, at different temperatures)");
  }
  TemperatureTrend trend;
  trend.runs = t.size();
  trend.temperature_range_c = {distinct.front(), distinct.back()};
  for (double x : t) trend.mean_temperature_c += x / static_cast<double>(t.size());
  trend.accel_bias = FitLine(t, accel_bias);
  trend.accel_scale_factor = FitLine(t, accel_scale);
  trend.gyro_bias = FitLine(t, gyro_bias);
  return trend;
}

Result<ExplainedSpread> ExplainSpread(const std::vector<RunParameters>& runs,
                                      const ThermalModel& accel, const ThermalModel& gyro) {
  std::vector<Eigen::Vector3d> raw[2], corrected[2];
  for (const RunParameters& r : runs) {
    if (!r.temperature_c) continue;
    raw[0].push_back(r.accel_bias);
    raw[1].push_back(r.gyro_bias);
    corrected[0].push_back(r.accel_bias - accel.Change(*r.temperature_c));
    corrected[1].push_back(r.gyro_bias - gyro.Change(*r.temperature_c));
  }
  if (raw[0].size() < 2) {
    return Status::InvalidInput(std::to_string(raw[0].size()) +
                                " run(s) with a temperature: the spread needs two");
  }
  ExplainedSpread out;
  out.runs = raw[0].size();
  const double dof = static_cast<double>(out.runs - 1);
  for (int s = 0; s < 2; ++s) {
    const Eigen::Vector3d before = SumOfSquares(raw[s]), after = SumOfSquares(corrected[s]);
    Eigen::Vector3d& fraction = s ? out.gyro_bias_fraction : out.accel_bias_fraction;
    (s ? out.gyro_bias_std_after : out.accel_bias_std_after) = (after / dof).cwiseSqrt();
    for (int a = 0; a < 3; ++a) fraction[a] = before[a] > 0 ? 1 - after[a] / before[a] : 0;
  }
  return out;
}

}  // namespace imucal
