// Six-position calibration: orientation detection, the seed's two-position
// formulas, the 12-parameter least-squares fit, and the gyro observability verdict.
#include "core/six_position.h"

#include <array>
#include <cmath>
#include <cstdio>

#include <Eigen/LU>

#include "core/earth.h"
#include "core/messages.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

std::string VectorText(const Eigen::Vector3d& v) {
  return Format("(%.4g, %.4g, %.4g)", v.x(), v.y(), v.z());
}

struct DetectedPose {
  Orientation orientation;
  double tilt_deg;
};

// Which axis is up, from the mean specific force; errors when no axis is near vertical
// or |f| is far from g.
Result<DetectedPose> DetectOrientation(const PositionSummary& p, double g,
                                      const SixPositionOptions& o) {
  const Eigen::Vector3d f = p.accel_mean();
  const double norm = f.norm();
  if (!(std::abs(norm - g) <= o.max_gravity_error * g)) {
    std::string hint = "check the accelerometer unit (accel_unit)";
    if (std::abs(norm * kStandardGravity_m_s2 - g) <= o.max_gravity_error * g) {
      hint = "the readings look like g: set accel_unit=g";
    } else if (std::abs(norm / kStandardGravity_m_s2 - g) <= o.max_gravity_error * g) {
      hint = "the readings look like m/s2: set accel_unit=m/s2";
    }
    return Status::InvalidInput(p.file + ": mean specific force " + VectorText(f) +
                                Format(" m/s2 has magnitude %.4g m/s2, but gravity is %.4g m/s2; ",
                                       norm, g) +
                                hint);
  }
  Eigen::Index axis = 0;
  f.cwiseAbs().maxCoeff(&axis);
  const Orientation orientation{static_cast<int>(axis), f[axis] > 0 ? 1 : -1};
  const double tilt_deg =
      std::atan2(std::sqrt(norm * norm - f[axis] * f[axis]), std::abs(f[axis])) / kRadPerDeg;
  if (tilt_deg > o.max_tilt_deg) {
    return Status::InvalidInput(
        p.file + ": mean specific force " + VectorText(f) + " m/s2 is " +
        Format("%.1f deg from the nearest axis ", tilt_deg) + Name(orientation) +
        Format("; a six-position pose needs one axis within %.1f deg of vertical",
               o.max_tilt_deg));
  }
  if (p.label && !(*p.label == orientation)) {
    return Status::InvalidInput(p.file + ": labelled " + Name(*p.label) + " but the data shows " +
                                Name(orientation) + " up (mean specific force " + VectorText(f) +
                                " m/s2)");
  }
  return DetectedPose{orientation, tilt_deg};
}

// Orders the poses +x, -x, +y, -y, +z, -z; errors on a missing or repeated pose.
Result<std::vector<CalibratedPosition>> OrderPositions(std::vector<PositionSummary> positions,
                                                       double g, const SixPositionOptions& o) {
  if (positions.size() != 6) {
    return Status::InvalidInput(
        "a six-position test needs six recordings, one per axis up and one per axis down; got " +
        std::to_string(positions.size()));
  }
  for (const PositionSummary& p : positions) {
    if (!p.device_id.empty() && !positions[0].device_id.empty() &&
        p.device_id != positions[0].device_id) {
      return Status::InvalidInput("the six recordings must come from one IMU, but '" +
                                  positions[0].file + "' has DeviceId " + positions[0].device_id +
                                  " and '" + p.file + "' has DeviceId " + p.device_id);
    }
  }
  std::array<std::optional<CalibratedPosition>, 6> slots;
  std::string repeated;
  for (PositionSummary& p : positions) {
    Result<DetectedPose> pose = DetectOrientation(p, g, o);
    if (!pose.ok()) return pose.status();
    auto& slot = slots[pose->orientation.index()];
    if (slot) {
      repeated += (repeated.empty() ? "" : "; ") + Name(pose->orientation) + " is up in both '" +
                  slot->summary.file + "' and '" + p.file + "'";
      continue;
    }
    CalibratedPosition c;
    c.orientation = pose->orientation;
    c.tilt_deg = pose->tilt_deg;
    c.summary = std::move(p);
    slot = std::move(c);
  }
  if (!repeated.empty()) {
    std::string missing;
    for (int i = 0; i < 6; ++i) {
      if (!slots[i]) missing += (missing.empty() ? "" : ", ") + Name(Orientation::FromIndex(i));
    }
    return Status::InvalidInput(repeated + "; missing: " + missing);
  }
  std::vector<CalibratedPosition> ordered;
  for (auto& s : slots) ordered.push_back(std::move(*s));
  return ordered;
}

// Standard error of channel c's mean at each pose; nullopt if any is unknown.
std::optional<Eigen::Matrix<double, 3, 6>> StdErrors(const std::vector<CalibratedPosition>& ps,
                                                     int first_channel) {
  Eigen::Matrix<double, 3, 6> se;
  for (int p = 0; p < 6; ++p) {
    for (int a = 0; a < 3; ++a) {
      const auto& e = ps[p].summary.channels[first_channel + a].std_error;
      if (!e || !std::isfinite(*e)) return std::nullopt;
      se(a, p) = *e;
    }
  }
  return se;
}

// The seed's formulas on sensor channels [first_channel, first_channel + 3), with
// `reference` the magnitude the axis should read up (g, or the Earth-rate term).
TwoPositionEstimate TwoPosition(const std::vector<CalibratedPosition>& ps, int first_channel,
                                double reference) {
  TwoPositionEstimate e;
  const auto se = StdErrors(ps, first_channel);
  Eigen::Vector3d bias_se, scale_se;
  for (int k = 0; k < 3; ++k) {
    const double up = ps[2 * k].summary.channels[first_channel + k].mean;
    const double down = ps[2 * k + 1].summary.channels[first_channel + k].mean;
    e.bias[k] = (up + down) / 2;
    e.scale_factor[k] = (up - down - 2 * reference) / (2 * reference);
    if (se) {
      const double diff_se = std::hypot((*se)(k, 2 * k), (*se)(k, 2 * k + 1));
      bias_se[k] = diff_se / 2;
      scale_se[k] = diff_se / std::abs(2 * reference);
    }
  }
  if (se) {
    e.bias_std_error = bias_se;
    e.scale_factor_std_error = scale_se;
  }
  return e;
}

Correction DiagonalCorrection(const Eigen::Vector3d& scale_factor, const Eigen::Vector3d& bias) {
  Correction c;
  c.matrix = (Eigen::Vector3d::Ones() + scale_factor).cwiseInverse().asDiagonal();
  c.offset = bias;
  return c;
}

// [I + M | b] = U Aᵀ (A Aᵀ)⁻¹ over the six poses (DESIGN.md, "The core", item 4).
void FitLeastSquares(double g, AccelCalibration* acc, std::vector<CalibratedPosition>* positions) {
  const std::vector<CalibratedPosition>& ps = *positions;
  Eigen::Matrix<double, 3, 6> U;
  Eigen::Matrix<double, 4, 6> A = Eigen::Matrix<double, 4, 6>::Zero();
  for (int p = 0; p < 6; ++p) {
    U.col(p) = ps[p].summary.accel_mean();
    A(ps[p].orientation.axis, p) = g * ps[p].orientation.sign;
    A(3, p) = 1;
  }
  const Eigen::Matrix<double, 6, 4> W = A.transpose() * (A * A.transpose()).inverse();
  const Eigen::Matrix<double, 3, 4> X = U * W;
  const Eigen::Matrix3d M = X.leftCols<3>() - Eigen::Matrix3d::Identity();
  acc->bias = X.col(3);
  acc->scale_factor = M.diagonal();
  acc->misalignment = M;
  acc->misalignment.diagonal().setZero();
  const Eigen::Matrix<double, 3, 6> R = U - X * A;
  acc->residual_rms_m_s2 = std::sqrt(R.squaredNorm() / R.size());
  for (int p = 0; p < 6; ++p) (*positions)[p].accel_residual_m_s2 = R.col(p);
  if (const auto se = StdErrors(ps, 0)) {
    // Each estimate is linear in the pose means: var(X_ij) = Σ_p W_pj² se_ip².
    const Eigen::Matrix<double, 3, 4> X_se =
        (se->cwiseAbs2() * W.cwiseAbs2()).cwiseSqrt();
    acc->bias_std_error = X_se.col(3);
    acc->scale_factor_std_error = X_se.leftCols<3>().diagonal();
    Eigen::Matrix3d m_se = X_se.leftCols<3>();
    m_se.diagonal().setZero();
    acc->misalignment_std_error = m_se;
  }
  acc->correction.matrix = (Eigen::Matrix3d::Identity() + M).inverse();
  acc->correction.offset = acc->bias;
}

void JudgeGyroScale(const std::vector<CalibratedPosition>& ps, double earth_rate_up_rad_s,
                    const SixPositionOptions& o, GyroCalibration* gyro) {
  const auto se = StdErrors(ps, 3);
  if (!se) {
    gyro->scale_factor_note =
        "not observable: the pose summaries carry no standard errors (std and samples)";
    return;
  }
  Eigen::Vector3d snr;
  for (int k = 0; k < 3; ++k) {
    snr[k] = 2 * std::abs(earth_rate_up_rad_s) / std::hypot((*se)(k, 2 * k), (*se)(k, 2 * k + 1));
  }
  gyro->scale_factor_snr = snr;
  Eigen::Index worst = 0;
  snr.minCoeff(&worst);
  gyro->scale_factor_observable = snr[worst] >= o.min_gyro_scale_snr;
  const std::string signal = Format("the Earth-rate signal 2*Omega*sin(lat) = %.3g rad/s is %.3g "
                                    "times the standard error of w_up - w_down on the ",
                                    2 * std::abs(earth_rate_up_rad_s), snr[worst]) +
                             static_cast<char>('x' + worst) +
                             Format(" axis (needs %.3g)", o.min_gyro_scale_snr);
  gyro->scale_factor_note =
      gyro->scale_factor_observable
          ? "observable: " + signal
          : "not observable: " + signal +
                "; calibrate the gyroscope scale factor on a rate table instead";
}

}  // namespace

Status SixPositionOptions::Check() const {
  for (const Status& s : {CheckBounds("latitude_deg", latitude_deg, kLatitudeBounds),
                          CheckBounds("height_m", height_m, kHeightBounds),
                          gravity_m_s2 ? CheckBounds("gravity_m_s2", *gravity_m_s2, kGravityBounds)
                                       : Status::Ok()}) {
    if (!s.ok()) return s;
  }
  if (gravity_m_s2 && mode == Mode::kSeed) {
    return Status::InvalidInput(
        "field gravity_m_s2 cannot be used with mode seed, which uses standard g = 9.80665 m/s2")
        .At("/gravity_m_s2");
  }
  return Status::Ok();
}

std::string_view Name(Mode mode) { return mode == Mode::kSeed ? "seed" : "standard"; }

Result<Mode> ParseMode(std::string_view name) {
  if (name == "standard") return Mode::kStandard;
  if (name == "seed") return Mode::kSeed;
  return Status::InvalidInput("mode '" + std::string(name) + "' is not one of standard, seed");
}

std::string_view Name(AccelMethod method) {
  return method == AccelMethod::kTwoPosition ? "two_position" : "least_squares";
}

std::string_view Name(GravitySource source) {
  switch (source) {
    case GravitySource::kGiven: return "given";
    case GravitySource::kSeed: return "seed";
    case GravitySource::kWgs84: break;
  }
  return "wgs84";
}

Result<SixPositionCalibration> CalibrateSixPosition(std::vector<PositionSummary> positions,
                                                    const SixPositionOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  SixPositionCalibration cal;
  cal.mode = options.mode;
  cal.latitude_deg = options.latitude_deg;
  cal.height_m = options.height_m;
  const bool seed = options.mode == Mode::kSeed;
  if (seed) {
    cal.gravity_m_s2 = kStandardGravity_m_s2;
    cal.gravity_source = GravitySource::kSeed;
  } else if (options.gravity_m_s2) {
    cal.gravity_m_s2 = *options.gravity_m_s2;
    cal.gravity_source = GravitySource::kGiven;
  } else {
    cal.gravity_m_s2 = NormalGravity(options.latitude_deg, options.height_m);
    cal.gravity_source = GravitySource::kWgs84;
  }
  const double sin_lat = std::sin(options.latitude_deg * kRadPerDeg);
  cal.earth_rate_up_rad_s = kEarthRate_rad_s * sin_lat;

  Result<std::vector<CalibratedPosition>> ordered =
      OrderPositions(std::move(positions), cal.gravity_m_s2, options);
  if (!ordered.ok()) return ordered.status();
  cal.positions = std::move(ordered.value());
  const auto& ps = cal.positions;
  double temperature_sum = 0;
  int with_temperature = 0;
  for (const CalibratedPosition& p : ps) {
    if (!p.summary.temperature_c) continue;
    temperature_sum += *p.summary.temperature_c;
    ++with_temperature;
  }
  if (with_temperature > 0) cal.temperature_c = temperature_sum / with_temperature;

  AccelCalibration& acc = cal.accelerometer;
  acc.two_position = TwoPosition(ps, 0, cal.gravity_m_s2);
  if (seed) {
    acc.method = AccelMethod::kTwoPosition;
    acc.bias = acc.two_position.bias;
    acc.scale_factor = acc.two_position.scale_factor;
    acc.bias_std_error = acc.two_position.bias_std_error;
    acc.scale_factor_std_error = acc.two_position.scale_factor_std_error;
    acc.correction = DiagonalCorrection(acc.scale_factor, acc.bias);
  } else {
    acc.method = AccelMethod::kLeastSquares;
    FitLeastSquares(cal.gravity_m_s2, &acc, &cal.positions);
  }

  GyroCalibration& gyro = cal.gyroscope;
  const TwoPositionEstimate g2 =
      TwoPosition(ps, 3, seed ? kSeedEarthRate * sin_lat : cal.earth_rate_up_rad_s);
  gyro.bias = g2.bias;
  gyro.bias_std_error = g2.bias_std_error;
  JudgeGyroScale(ps, cal.earth_rate_up_rad_s, options, &gyro);
  if (seed || gyro.scale_factor_observable) {
    gyro.scale_factor = g2.scale_factor;
    gyro.scale_factor_std_error = g2.scale_factor_std_error;
  }
  if (seed) {
    gyro.scale_factor_note += "; the value is the seed's formula (Earth rate 15.04/3600 "
                              "against readings in rad/s), kept only to reproduce the report";
  }
  gyro.correction = gyro.scale_factor_observable
                        ? DiagonalCorrection(g2.scale_factor, g2.bias)
                        : Correction{Eigen::Matrix3d::Identity(), g2.bias};
  return cal;
}

}  // namespace imucal
