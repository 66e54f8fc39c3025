// Run-to-run differences, repeatability and drift.
#include "core/run_to_run.h"

#include <algorithm>
#include <cmath>
#include <functional>

namespace imucal {
namespace {

constexpr double kSecondsPerDay = 86400;

using Getter = std::function<Eigen::Vector3d(const RunParameters&)>;

ParameterStats Stats(const std::vector<RunParameters>& runs, const Getter& get) {
  const std::size_t n = runs.size();
  ParameterStats s;
  s.mean.setZero();
  for (const auto& r : runs) s.mean += get(r);
  s.mean /= n;
  s.std.setZero();
  for (const auto& r : runs) s.std += (get(r) - s.mean).cwiseAbs2();
  s.std = (s.std / (n - 1)).cwiseSqrt();
  s.max_abs_difference.setZero();
  for (std::size_t k = 1; k < n; ++k) {
    s.max_abs_difference = s.max_abs_difference.cwiseMax((get(runs[k]) - get(runs[k - 1])).cwiseAbs());
  }
  const bool timed = std::all_of(runs.begin(), runs.end(),
                                 [](const RunParameters& r) { return r.recorded_at_unix_s; });
  if (timed) {
    double t_mean = 0;
    for (const auto& r : runs) t_mean += *r.recorded_at_unix_s / kSecondsPerDay;
    t_mean /= n;
    double stt = 0;
    Eigen::Vector3d sty = Eigen::Vector3d::Zero();
    for (const auto& r : runs) {
      const double dt = *r.recorded_at_unix_s / kSecondsPerDay - t_mean;
      stt += dt * dt;
      sty += dt * (get(r) - s.mean);
    }
    if (stt > 0) s.drift_per_day = sty / stt;
  }
  return s;
}

void Flag(const std::vector<RunParameters>& runs, const Getter& get, const char* parameter,
          double tolerance, std::vector<RunFlag>* flags) {
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Eigen::Vector3d value = get(runs[i]);
    for (int a = 0; a < 3; ++a) {
      std::vector<double> others;
      for (std::size_t j = 0; j < runs.size(); ++j) {
        if (j != i) others.push_back(get(runs[j])[a]);
      }
      std::sort(others.begin(), others.end());
      const std::size_t m = others.size() / 2;
      const double median = others.size() % 2 ? others[m] : (others[m - 1] + others[m]) / 2;
      const double deviation = value[a] - median;
      if (std::abs(deviation) > tolerance) {
        flags->push_back({runs[i].run_id, parameter, a, deviation, tolerance});
      }
    }
  }
}

}  // namespace

Result<RunToRun> ComputeRunToRun(std::vector<RunParameters> runs, const DriftOptions& options) {
  if (runs.size() < 2) {
    return Status::InvalidInput("run-to-run statistics need at least two runs; got " +
                                std::to_string(runs.size()));
  }
  if (std::all_of(runs.begin(), runs.end(),
                  [](const RunParameters& r) { return r.recorded_at_unix_s; })) {
    std::stable_sort(runs.begin(), runs.end(), [](const RunParameters& a, const RunParameters& b) {
      return *a.recorded_at_unix_s < *b.recorded_at_unix_s;
    });
  }
  const bool gyro_scale = std::all_of(runs.begin(), runs.end(),
                                      [](const RunParameters& r) { return r.gyro_scale_factor; });
  const Getter accel_bias = [](const RunParameters& r) { return r.accel_bias; };
  const Getter accel_scale = [](const RunParameters& r) { return r.accel_scale_factor; };
  const Getter gyro_bias = [](const RunParameters& r) { return r.gyro_bias; };
  const Getter gyro_scale_get = [](const RunParameters& r) { return *r.gyro_scale_factor; };

  RunToRun out;
  for (const auto& r : runs) out.run_ids.push_back(r.run_id);
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const RunParameters& a = runs[k - 1];
    const RunParameters& b = runs[k];
    RunDifference d{a.run_id, b.run_id, b.accel_bias - a.accel_bias,
                    b.accel_scale_factor - a.accel_scale_factor, b.gyro_bias - a.gyro_bias,
                    std::nullopt};
    if (a.gyro_scale_factor && b.gyro_scale_factor) {
      d.gyro_scale_factor = *b.gyro_scale_factor - *a.gyro_scale_factor;
    }
    out.differences.push_back(std::move(d));
  }
  out.accel_bias = Stats(runs, accel_bias);
  out.accel_scale_factor = Stats(runs, accel_scale);
  out.gyro_bias = Stats(runs, gyro_bias);
  Flag(runs, accel_bias, "accelerometer.bias", options.accel_bias_tolerance_m_s2, &out.flags);
  Flag(runs, accel_scale, "accelerometer.scale_factor", options.accel_scale_factor_tolerance,
       &out.flags);
  Flag(runs, gyro_bias, "gyroscope.bias", options.gyro_bias_tolerance_rad_s, &out.flags);
  if (gyro_scale) {
    out.gyro_scale_factor = Stats(runs, gyro_scale_get);
    Flag(runs, gyro_scale_get, "gyroscope.scale_factor", options.gyro_scale_factor_tolerance,
         &out.flags);
  }
  return out;
}

}  // namespace imucal
