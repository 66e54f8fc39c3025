#include "core/uncertainty.h"

#include <cmath>

#include <Eigen/LU>

#include "core/earth.h"
#include "core/text_scan.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

// W = Aᵀ (A Aᵀ)⁻¹ of the least-squares fit (core/six_position.cc), rows in pose order.
Eigen::Matrix<double, 6, 4> Weights(const SixPositionCalibration& cal) {
  Eigen::Matrix<double, 4, 6> A = Eigen::Matrix<double, 4, 6>::Zero();
  for (int p = 0; p < 6; ++p) {
    const Orientation o = cal.positions[p].orientation;
    A(o.axis, p) = cal.gravity_m_s2 * o.sign;
    A(3, p) = 1;
  }
  return A.transpose() * (A * A.transpose()).inverse();
}

// The accelerometer's uncertainties from a 3×4 one of [I + M | b].
AccelUncertainty FromX(const Eigen::Matrix<double, 3, 4>& u) {
  AccelUncertainty a;
  a.bias = u.col(3);
  a.scale_factor = u.leftCols<3>().diagonal();
  a.misalignment = u.leftCols<3>();
  a.misalignment.diagonal().setZero();
  return a;
}

UncertaintyContribution Noise(const SixPositionCalibration& cal) {
  const AccelCalibration& acc = cal.accelerometer;
  const GyroCalibration& gyro = cal.gyroscope;
  UncertaintyContribution c{"noise",
                            "standard errors of the pose means (batch means of each recording)",
                            true,
                            {*acc.bias_std_error, *acc.scale_factor_std_error,
                             *acc.misalignment_std_error},
                            {*gyro.bias_std_error, std::nullopt}};
  if (gyro.scale_factor) c.gyroscope.scale_factor = *gyro.scale_factor_std_error;
  return c;
}

UncertaintyContribution Gravity(const SixPositionCalibration& cal, const UncertaintyInputs& in) {
  const bool given = cal.gravity_source == GravitySource::kGiven;
  const double u = in.gravity_m_s2.value_or(given ? kGivenGravityUncertainty_m_s2
                                                   : kWgs84GravityUncertainty_m_s2);
  UncertaintyContribution c;
  c.source = "gravity";
  c.basis = given ? Format("measured local gravity %.7g m/s2, standard uncertainty %.2g m/s2",
                           cal.gravity_m_s2, u)
                  : Format("WGS-84 normal gravity %.7g m/s2 at %.5g deg, %.4g m: standard "
                           "uncertainty %.2g m/s2 for the local anomaly and the height",
                           cal.gravity_m_s2, cal.latitude_deg, cal.height_m, u);
  // I + M scales with 1/g; the bias does not depend on g.
  const AccelCalibration& acc = cal.accelerometer;
  const double rel = u / cal.gravity_m_s2;
  c.accelerometer.scale_factor = (Eigen::Vector3d::Ones() + acc.scale_factor).cwiseAbs() * rel;
  c.accelerometer.misalignment = acc.misalignment.cwiseAbs() * rel;
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  return c;
}

UncertaintyContribution Fixture(const SixPositionCalibration& cal, const UncertaintyInputs& in,
                                const Eigen::Matrix<double, 6, 4>& W) {
  const double theta = in.fixture_deg * kRadPerDeg;
  const double g = cal.gravity_m_s2;
  Eigen::Matrix3d I_M = Eigen::Matrix3d::Identity() + cal.accelerometer.misalignment;
  I_M.diagonal() += cal.accelerometer.scale_factor;
  // Each pose tilts independently about its two horizontal axes.
  Eigen::Matrix<double, 3, 4> var = Eigen::Matrix<double, 3, 4>::Zero();
  for (int p = 0; p < 6; ++p) {
    for (int a = 0; a < 3; ++a) {
      if (a == cal.positions[p].orientation.axis) continue;
      const Eigen::Vector3d du = g * theta * I_M.col(a);
      var += (du * W.row(p)).cwiseAbs2();
    }
  }
  UncertaintyContribution c;
  c.source = "fixture";
  c.basis = Format("orientation of each pose, standard uncertainty %.3g deg about each "
                   "horizontal axis",
                   in.fixture_deg);
  c.accelerometer = FromX(var.cwiseSqrt());
  // Up and down means: a tilt toward north lets in the horizontal Earth rate.
  const double horizontal_rate =
      kEarthRate_rad_s * std::cos(cal.latitude_deg * kRadPerDeg);
  c.gyroscope.bias = Eigen::Vector3d::Constant(horizontal_rate * theta / std::sqrt(2.0));
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  return c;
}

// A bias coefficient bounded by ±c (rectangular, u = c/√3) moves every pose by
// k (T_p − T̄) on each axis: one unknown k per axis, so the poses' effects add
// before squaring.
UncertaintyContribution Temperature(const SixPositionCalibration& cal,
                                    const UncertaintyInputs& in,
                                    const Eigen::Matrix<double, 6, 4>& W) {
  UncertaintyContribution c;
  c.source = "temperature";
  Eigen::Matrix<double, 6, 1> dT;
  for (int p = 0; p < 6; ++p) {
    const std::optional<double>& t = cal.positions[p].summary.temperature_c;
    if (!t || !cal.temperature_c) {
      c.evaluated = false;
      c.basis = "not evaluated: the recordings have no temperature";
      return c;
    }
    dT[p] = *t - *cal.temperature_c;
  }
  if (!in.accel_bias_tempco_m_s2_per_c || !in.gyro_bias_tempco_rad_s_per_c) {
    c.evaluated = false;
    c.basis = Format("not evaluated: no bias temperature coefficients given (the poses span "
                     "%.3g degC)",
                     dT.maxCoeff() - dT.minCoeff());
    return c;
  }
  const double ka = *in.accel_bias_tempco_m_s2_per_c / std::sqrt(3.0);
  const double kg = *in.gyro_bias_tempco_rad_s_per_c / std::sqrt(3.0);
  c.basis = Format("poses span %.3g degC about the run's %.4g degC; bias coefficients within "
                   "+-%.3g m/s2/degC and +-%.3g rad/s/degC",
                   dT.maxCoeff() - dT.minCoeff(), *cal.temperature_c,
                   *in.accel_bias_tempco_m_s2_per_c, *in.gyro_bias_tempco_rad_s_per_c);
  const Eigen::RowVector4d effect = (dT.transpose() * W).cwiseAbs();  // δX_ij = k_i effect_j
  c.accelerometer = FromX(Eigen::Vector3d::Constant(ka) * effect);
  const double two_rate = 2 * std::abs(cal.earth_rate_up_rad_s);
  Eigen::Vector3d scale;
  for (int i = 0; i < 3; ++i) {
    const double up = dT[2 * i], down = dT[2 * i + 1];
    c.gyroscope.bias[i] = kg * std::abs((up + down) / 2);
    scale[i] = kg * std::abs(up - down) / two_rate;
  }
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = scale;
  return c;
}

}  // namespace

Result<UncertaintyBudget> SixPositionUncertainty(const SixPositionCalibration& cal,
                                                 const UncertaintyInputs& in) {
  if (cal.mode == Mode::kSeed) {
    return Status::InvalidInput("seed mode reproduces the report's numbers, which state no "
                                "uncertainty; calibrate in standard mode for a budget");
  }
  const AccelCalibration& acc = cal.accelerometer;
  if (!acc.bias_std_error || !acc.misalignment_std_error || !cal.gyroscope.bias_std_error) {
    return Status::InvalidInput("the poses carry no standard errors (summaries without std and "
                                "samples): the noise of the means, and so the uncertainty, is "
                                "unknown");
  }
  if (!(in.fixture_deg >= 0 && in.fixture_deg <= 5)) {
    return Status::InvalidInput(Format("fixture uncertainty %g deg is not within 0..5", in.fixture_deg));
  }
  if (in.gravity_m_s2 && !(*in.gravity_m_s2 >= 0 && *in.gravity_m_s2 <= 0.1)) {
    return Status::InvalidInput(
        Format("gravity uncertainty %g m/s2 is not within 0..0.1", *in.gravity_m_s2));
  }
  const Eigen::Matrix<double, 6, 4> W = Weights(cal);
  UncertaintyBudget b;
  b.contributions = {Noise(cal), Gravity(cal, in), Fixture(cal, in, W), Temperature(cal, in, W)};
  AccelUncertainty& a = b.accelerometer;
  GyroUncertainty& g = b.gyroscope;
  if (cal.gyroscope.scale_factor) g.scale_factor = Eigen::Vector3d::Zero();
  for (const UncertaintyContribution& c : b.contributions) {
    if (!c.evaluated) continue;
    a.bias += c.accelerometer.bias.cwiseAbs2();
    a.scale_factor += c.accelerometer.scale_factor.cwiseAbs2();
    a.misalignment += c.accelerometer.misalignment.cwiseAbs2();
    g.bias += c.gyroscope.bias.cwiseAbs2();
    if (g.scale_factor && c.gyroscope.scale_factor) {
      *g.scale_factor += c.gyroscope.scale_factor->cwiseAbs2();
    }
  }
  a.bias = a.bias.cwiseSqrt();
  a.scale_factor = a.scale_factor.cwiseSqrt();
  a.misalignment = a.misalignment.cwiseSqrt();
  g.bias = g.bias.cwiseSqrt();
  if (g.scale_factor) *g.scale_factor = g.scale_factor->cwiseSqrt();
  return b;
}

}  // namespace imucal
