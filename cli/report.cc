// Text reports: per-pose table, parameters with units and standard errors, verdicts.
#include "cli/report.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "core/units.h"
#include "domain/noise_json.h"

namespace imucal::cli {
namespace {

constexpr double kRadPerSToDegPerH = 3600 / kRadPerDeg;

void Add(std::string* out, const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  *out += buf;
}

double At(const std::optional<Eigen::Vector3d>& v, int i) { return v ? (*v)[i] : std::nan(""); }

std::string Matrix(const Eigen::Matrix3d& m, const char* indent, double scale, const char* fmt) {
  std::string out;
  for (int i = 0; i < 3; ++i) {
    out += indent;
    for (int j = 0; j < 3; ++j) Add(&out, fmt, m(i, j) * scale);
    out += "\n";
  }
  return out;
}

}  // namespace

std::string Report(const SixPositionCalibration& cal) {
  std::string out;
  Add(&out, "imucal six-position calibration, mode %s\n", std::string(Name(cal.mode)).c_str());
  Add(&out, "gravity %.6f m/s2 (%s; latitude %.4f deg, height %.1f m); Earth rate on the up axis "
            "%.4e rad/s\n\n",
      cal.gravity_m_s2, std::string(Name(cal.gravity_source)).c_str(), cal.latitude_deg,
      cal.height_m, cal.earth_rate_up_rad_s);

  Add(&out, "pose  samples  outliers(ax ay az gx gy gz)  tilt deg  accel mean m/s2"
            "                  gyro mean rad/s                      file\n");
  for (const CalibratedPosition& p : cal.positions) {
    const auto& ch = p.summary.channels;
    const Eigen::Vector3d f = p.summary.accel_mean(), w = p.summary.gyro_mean();
    Add(&out, "%-4s  %7zu  %4zu %4zu %4zu %4zu %4zu %4zu  %8.3f  %10.6f %10.6f %10.6f  "
              "%11.3e %11.3e %11.3e  %s\n",
        Name(p.orientation).c_str(), p.summary.rows, ch[0].outliers_removed,
        ch[1].outliers_removed, ch[2].outliers_removed, ch[3].outliers_removed,
        ch[4].outliers_removed, ch[5].outliers_removed, p.tilt_deg, f.x(), f.y(), f.z(), w.x(),
        w.y(), w.z(), p.summary.file.c_str());
  }

  const AccelCalibration& a = cal.accelerometer;
  Add(&out, "\nAccelerometer, %s (u = (I + M) a + b)\n",
      a.method == AccelMethod::kLeastSquares ? "12-parameter least squares over six poses"
                                             : "two-position formulas of the seed");
  Add(&out, "  axis  bias m/s2 (+-1 sigma)        bias mg   scale factor ppm (+-1 sigma)\n");
  for (int k = 0; k < 3; ++k) {
    Add(&out, "  %c     %+11.6f +- %9.6f  %+8.3f  %+10.1f +- %7.1f\n", 'x' + k, a.bias[k],
        At(a.bias_std_error, k), a.bias[k] / kStandardGravity_m_s2 * 1e3, a.scale_factor[k] * 1e6,
        At(a.scale_factor_std_error, k) * 1e6);
  }
  if (a.method == AccelMethod::kLeastSquares) {
    out += "  misalignment M off-diagonal, mrad (row: output axis, column: input axis)\n";
    out += Matrix(a.misalignment, "   ", 1e3, " %+9.3f");
    Add(&out, "  residual rms %.3e m/s2\n", a.residual_rms_m_s2.value_or(std::nan("")));
    out += "  two-position formulas (seed) for comparison:\n";
    for (int k = 0; k < 3; ++k) {
      Add(&out, "  %c     bias %+11.6f m/s2   scale factor %+10.1f ppm\n", 'x' + k,
          a.two_position.bias[k], a.two_position.scale_factor[k] * 1e6);
    }
  }

  const GyroCalibration& g = cal.gyroscope;
  out += "\nGyroscope (two-position formulas)\n";
  out += "  axis  bias rad/s (+-1 sigma)        bias deg/h   scale factor\n";
  for (int k = 0; k < 3; ++k) {
    Add(&out, "  %c     %+11.4e +- %9.2e  %+10.2f   ", 'x' + k, g.bias[k], At(g.bias_std_error, k),
        g.bias[k] * kRadPerSToDegPerH);
    if (g.scale_factor) {
      Add(&out, "%+.6f +- %.2e\n", (*g.scale_factor)[k], At(g.scale_factor_std_error, k));
    } else {
      out += "not observable\n";
    }
  }
  Add(&out, "  scale factor %s\n", g.scale_factor_note.c_str());

  out += "\nCorrection a device applies: x = C (raw - b)\n";
  out += "  accelerometer C:\n" + Matrix(a.correction.matrix, "   ", 1, " %12.9f");
  Add(&out, "  accelerometer b: %+.6f %+.6f %+.6f m/s2\n", a.correction.offset.x(),
      a.correction.offset.y(), a.correction.offset.z());
  out += "  gyroscope C:\n" + Matrix(g.correction.matrix, "   ", 1, " %12.9f");
  Add(&out, "  gyroscope b: %+.4e %+.4e %+.4e rad/s\n", g.correction.offset.x(),
      g.correction.offset.y(), g.correction.offset.z());
  return out;
}

std::string Report(const RunToRun& drift) {
  std::string out;
  Add(&out, "run-to-run statistics over %zu runs\n", drift.run_ids.size());
  for (const RunDifference& d : drift.differences) {
    Add(&out, "\nbetween %s and %s\n", d.from_run.c_str(), d.to_run.c_str());
    Add(&out, "                      %14s %14s %14s\n", "X", "Y", "Z");
    Add(&out, "  accel bias m/s2     %+14.6f %+14.6f %+14.6f\n", d.accel_bias.x(), d.accel_bias.y(),
        d.accel_bias.z());
    Add(&out, "  accel scale         %+14.6f %+14.6f %+14.6f\n", d.accel_scale_factor.x(),
        d.accel_scale_factor.y(), d.accel_scale_factor.z());
    Add(&out, "  gyro bias rad/s     %+14.6f %+14.6f %+14.6f\n", d.gyro_bias.x(), d.gyro_bias.y(),
        d.gyro_bias.z());
    if (d.gyro_scale_factor) {
      Add(&out, "  gyro scale          %+14.6f %+14.6f %+14.6f\n", d.gyro_scale_factor->x(),
          d.gyro_scale_factor->y(), d.gyro_scale_factor->z());
    }
  }
  const auto stats = [&](const char* name, const ParameterStats& s) {
    Add(&out, "\n%s\n", name);
    Add(&out, "  mean                %+14.6e %+14.6e %+14.6e\n", s.mean.x(), s.mean.y(), s.mean.z());
    Add(&out, "  std (repeatability) %14.6e %14.6e %14.6e\n", s.std.x(), s.std.y(), s.std.z());
    Add(&out, "  max |difference|    %14.6e %14.6e %14.6e\n", s.max_abs_difference.x(),
        s.max_abs_difference.y(), s.max_abs_difference.z());
    if (s.drift_per_day) {
      Add(&out, "  drift per day       %+14.6e %+14.6e %+14.6e\n", s.drift_per_day->x(),
          s.drift_per_day->y(), s.drift_per_day->z());
    } else {
      out += "  drift per day       (needs recorded_at on every run)\n";
    }
  };
  stats("accelerometer bias, m/s2", drift.accel_bias);
  stats("accelerometer scale factor", drift.accel_scale_factor);
  stats("gyroscope bias, rad/s", drift.gyro_bias);
  if (drift.gyro_scale_factor) {
    stats("gyroscope scale factor", *drift.gyro_scale_factor);
  } else {
    out += "\ngyroscope scale factor: not in every run (not observable), no statistics\n";
  }
  out += drift.flags.empty() ? "\nno run outside its tolerance band\n" : "\nflags:\n";
  for (const RunFlag& f : drift.flags) {
    Add(&out, "  run %s: %s %c is %+.3e from the other runs' mean (tolerance %.3e)\n",
        f.run_id.c_str(), f.parameter.c_str(), 'x' + f.axis, f.deviation, f.tolerance);
  }
  return out;
}

std::string Report(const RecordingAllan& allan) {
  std::string out;
  Add(&out, "imucal Allan deviation (overlapping), tau0 %.6g s\n", allan.tau0_s);
  static const char* kTerms[3] = {"N random walk", "B bias instability", "K rate random walk"};
  for (int c = 0; c < kChannelCount; ++c) {
    if (!allan.channels[c]) continue;
    const AllanAnalysis& a = *allan.channels[c];
    Add(&out, "\n%s (%lld samples, %.0f s)\n", kChannelNames[c],
        static_cast<long long>(a.samples), a.samples * a.tau0_s);
    const NoiseTerm* terms[3] = {&a.random_walk, &a.bias_instability, &a.rate_random_walk};
    for (int t = 0; t < 3; ++t) {
      const NoiseTermUnits& u = UnitsOf(c / 3, t);
      if (!terms[t]->resolved) {
        Add(&out, "  %-20s not resolved: %s\n", kTerms[t], terms[t]->reason.c_str());
        continue;
      }
      const double k = u.to_datasheet;
      const char* where = t == 2 ? "fitted, dominant from tau" : "read at tau";
      Add(&out, "  %-20s %.4g %s (68%%: %.4g-%.4g) = %.4g %s, %s %.4g s\n", kTerms[t],
          terms[t]->value * k, u.datasheet, terms[t]->low * k, terms[t]->high * k,
          terms[t]->value, u.si, where, terms[t]->tau_s);
    }
    out += "  tau s        adev          68% interval              edf  noise\n";
    for (const AllanPoint& p : a.points) {
      Add(&out, "  %-11.5g  %-12.5e  %-11.5e-%-11.5e  %7.1f  %s\n", p.tau_s, p.deviation, p.low,
          p.high, p.edf, Name(p.noise));
    }
  }
  return out;
}

std::string Report(const RateTableCalibration& cal) {
  std::string out;
  Add(&out, "imucal rate-table gyro calibration; Earth rate along the table axis %.4e rad/s\n\n",
      cal.earth_rate_up_rad_s);
  out += "step  axis  rate deg/s   measured rad/s (x y z)                 file\n";
  for (std::size_t i = 0; i < cal.steps.size(); ++i) {
    const RateTableStepResult& s = cal.steps[i];
    Add(&out, "%4zu  %-4s  %+10.3f  %+12.6e %+12.6e %+12.6e  %s\n", i + 1, Name(s.axis).c_str(),
        s.rate_rad_s / kRadPerDeg, s.measured_rad_s.x(), s.measured_rad_s.y(),
        s.measured_rad_s.z(), s.file.c_str());
  }
  out += "\nPer axis (w~ = (1 + S) w + b over the axis's steps)\n";
  out += "  axis  bias deg/h (+-1 sigma)     scale factor ppm (+-1 sigma)  asymmetry ppm  "
         "nonlinearity ppm\n";
  for (int i = 0; i < 3; ++i) {
    if (!cal.axes[i]) continue;
    const AxisRateCalibration& a = *cal.axes[i];
    const auto figure = [](const std::optional<double>& v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%+.1f", v.value_or(0));
      return v ? std::string(buf) : std::string("n/a");
    };
    Add(&out, "  %c     %+10.3f +- %8.3f     %+10.1f +- %7.1f        %-13s  %s\n", 'x' + i,
        a.bias_rad_s * kRadPerSToDegPerH, a.bias_std_error.value_or(std::nan("")) * kRadPerSToDegPerH,
        a.scale_factor * 1e6, a.scale_factor_std_error.value_or(std::nan("")) * 1e6,
        figure(a.asymmetry_ppm).c_str(), figure(a.nonlinearity_ppm).c_str());
    for (const auto& p : a.pairs) {
      Add(&out, "        +-%.3g deg/s pair: scale factor %+.1f ppm, bias %+.3f deg/h\n",
          p.rate_rad_s / kRadPerDeg, p.scale_factor * 1e6, p.bias_rad_s * kRadPerSToDegPerH);
    }
  }
  if (!cal.full) {
    Add(&out, "\nNo full model: %s\n", cal.full_reason.c_str());
    return out;
  }
  const RateTableCalibration::Full& f = *cal.full;
  out += "\nFull model w~ = (I + M) w + b over all turning steps\n";
  for (int k = 0; k < 3; ++k) {
    Add(&out, "  %c  bias %+.4e rad/s (%+.3f deg/h)  scale factor %+.1f ppm\n", 'x' + k,
        f.bias[k], f.bias[k] * kRadPerSToDegPerH, f.scale_factor[k] * 1e6);
  }
  out += "  misalignment M off-diagonal, mrad (row: output axis, column: input axis)\n";
  out += Matrix(f.misalignment, "   ", 1e3, " %+9.3f");
  out += "  correction C = (I + M)^-1:\n" + Matrix(f.correction.matrix, "   ", 1, " %12.9f");
  return out;
}

std::string Report(const MultiPositionCalibration& cal) {
  const std::string accel_unit = cal.accel_unit(), gyro_unit = cal.gyro_unit();
  std::string out;
  Add(&out, "imucal multi-position calibration (Tedaldi, Pretto, Menegatti 2014)\n");
  Add(&out, "gravity %.6f m/s2; %zu static intervals, %d distinct orientations; threshold %g x "
            "the initial variance\n",
      cal.gravity_m_s2, cal.intervals.size(), cal.distinct_orientations, cal.threshold_multiple);
  const struct {
    const char* name;
    const TedaldiTriad* t;
    const std::string* unit;
    const char* si;
  } sensors[] = {{"Accelerometer a", &cal.accelerometer, &accel_unit, "m/s2"},
                 {"Gyroscope w", &cal.gyroscope, &gyro_unit, "rad/s"}};
  for (const auto& s : sensors) {
    Add(&out, "\n%s = T K (r - b), r in %s\n", s.name, s.unit->c_str());
    for (int k = 0; k < 3; ++k) {
      Add(&out, "  %c  K %.6e %s per %s (+- %.1e)   b %+.6e %s (+- %.1e)\n", 'x' + k, s.t->scale[k],
          s.si, s.unit->c_str(), At(s.t->scale_std_error, k), s.t->bias[k], s.unit->c_str(),
          At(s.t->bias_std_error, k));
    }
    out += "  T:\n" + Matrix(s.t->t, "   ", 1, " %12.9f");
    Add(&out, "  residual rms %.3e %s\n", s.t->residual_rms, s.t == &cal.gyroscope ? "rad" : "m/s2");
  }
  return out;
}

std::string Report(const ThermalCalibration& cal) {
  std::string out;
  Add(&out, "imucal thermal calibration: %.0f s, %zu bins of %.2g °C, temperature smoothed over %.3g s\n",
      cal.duration_s, cal.bins.size(), cal.bin_width_c, cal.smoothing_s);
  Add(&out, "largest rate %.2f °C/min; reading's lag %.1f s (%s)\n", cal.max_rate_c_per_min,
      cal.temperature_lag_s, cal.lag_source.c_str());
  const struct {
    const char* name;
    const ThermalModel* model;
    const char* unit;
    double to_unit;  // SI to the unit shown
  } sensors[] = {{"accelerometer", &cal.accelerometer, "mg", 1000 / kStandardGravity_m_s2},
                 {"gyroscope", &cal.gyroscope, "deg/s", 1 / kRadPerDeg}};
  for (const auto& s : sensors) {
    const ThermalModel& m = *s.model;
    Add(&out, "\n%s: order %d (%s), about %.2f °C, over %.2f to %.2f °C\n", s.name, m.order,
        cal.order_criterion.c_str(), m.reference_temperature_c, m.temperature_range_c[0],
        m.temperature_range_c[1]);
    for (int a = 0; a < 3; ++a) {
      Add(&out, "  %c:", 'x' + a);
      for (std::size_t k = 0; k < m.coefficients[a].size(); ++k) {
        Add(&out, "  c%zu %+.4e ± %.1e", k + 1, m.coefficients[a][k] * s.to_unit,
            m.coefficient_std_errors[a][k] * s.to_unit);
      }
      const Eigen::Vector3d low = m.Change(m.temperature_range_c[0]), high = m.Change(m.temperature_range_c[1]);
      Add(&out, "  %s/°C^k; change %+.4g to %+.4g %s, residual %.2g %s\n", s.unit, low[a] * s.to_unit,
          high[a] * s.to_unit, s.unit, m.residual_rms[a] * s.to_unit, s.unit);
    }
  }
  return out;
}

}  // namespace imucal::cli
