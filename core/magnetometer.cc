#include "core/magnetometer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Dense>

#include "core/levenberg_marquardt.h"
#include "core/messages.h"

namespace imucal {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;

Eigen::Matrix3d Symmetric(const double* p) {  // xx, yy, zz, xy, xz, yz
  Eigen::Matrix3d w;
  w << p[0], p[3], p[4], p[3], p[1], p[5], p[4], p[5], p[2];
  return w;
}

Eigen::Matrix3d Rotation(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

// The algebraic start: offset and symmetric W with |W (x − o)| ≈ F.
struct Ellipsoid {
  Eigen::Vector3d offset;
  Eigen::Matrix3d w;
  double radius;  // geometric mean of the semi-axes
};
Result<Ellipsoid> AlgebraicFit(const std::vector<Eigen::Vector3d>& mag) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : mag) mean += m;
  mean /= static_cast<double>(mag.size());
  const auto n = static_cast<Eigen::Index>(mag.size());
  Eigen::MatrixXd d(n, 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x = mag[static_cast<std::size_t>(i)] - mean;
    d.row(i) << x.x() * x.x(), x.y() * x.y(), x.z() * x.z(), 2 * x.x() * x.y(),
        2 * x.x() * x.z(), 2 * x.y() * x.z(), 2 * x.x(), 2 * x.y(), 2 * x.z();
  }
  const Eigen::VectorXd v = d.colPivHouseholderQr().solve(Eigen::VectorXd::Ones(n));
  const Eigen::Matrix3d a = Symmetric(v.data());
  const Eigen::Vector3d b = v.tail<3>();
  const Eigen::Vector3d centre = -a.ldlt().solve(b);
  const double k = 1 + centre.dot(a * centre);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> shape(a / k);
  if (!(k > 0) || shape.eigenvalues().minCoeff() <= 0 || !shape.eigenvalues().allFinite()) {
    return Status::InvalidInput(
        "the readings do not lie on an ellipsoid (the fitted quadric is not one): turn the "
        "sensor through many more orientations, each side up in turn");
  }
  const Eigen::Vector3d axes = shape.eigenvalues().cwiseSqrt().cwiseInverse();
  const double radius = std::cbrt(axes.prod());
  const Eigen::Matrix3d root = shape.eigenvectors() *
                               shape.eigenvalues().cwiseSqrt().asDiagonal() *
                               shape.eigenvectors().transpose();
  return Ellipsoid{centre + mean, radius * root, radius};
}

// RMS of differences of the norms kNoiseLag samples apart over √2: one sample's
// noise, which turning the sensor does not change. Not of successive samples: a log
// faster than the sensor repeats readings, and a sensor that averages correlates
// neighbours, and either would understate the noise.
constexpr std::size_t kNoiseLag = 5;
double NormNoise(const std::vector<double>& norms) {
  double sum = 0;
  for (std::size_t i = kNoiseLag; i < norms.size(); ++i) sum += std::pow(norms[i] - norms[i - kNoiseLag], 2);
  return std::sqrt(sum / static_cast<double>(norms.size() - kNoiseLag) / 2);
}

// The 24 rotations that take axes to axes: starts for the mounting, which may be
// turned by right angles (an external compass).
std::vector<Eigen::Matrix3d> AxisRotations() {
  std::vector<Eigen::Matrix3d> out;
  const int permutations[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : permutations) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
      for (int row = 0; row < 3; ++row) r(row, p[row]) = (signs >> row) & 1 ? -1 : 1;
      if (r.determinant() > 0) out.push_back(r);
    }
  }
  return out;
}

}  // namespace

int CoverageSection(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d u = direction.normalized();
  const int band = std::clamp(static_cast<int>((u.z() + 1) / 2 * kCoverageBands), 0, kCoverageBands - 1);
  const double longitude = std::atan2(u.y(), u.x()) + std::numbers::pi;  // 0 .. 2π
  const int sector = std::clamp(static_cast<int>(longitude / (2 * std::numbers::pi) * kCoverageSectors),
                                0, kCoverageSectors - 1);
  return band * kCoverageSectors + sector;
}

Status MagnetometerOptions::Check() const {
  if (field_strength && !(std::isfinite(*field_strength) && *field_strength > 0)) {
    return Status::InvalidInput(text::Format("field_strength: %g must be a positive number", *field_strength));
  }
  if (!(sample_rate_hz > 0 && sample_rate_hz <= 100000)) {
    return Status::InvalidInput(text::Format("sample_rate_hz: %g is outside 0 to 100000 Hz", sample_rate_hz));
  }
  if (min_samples < 20) return Status::InvalidInput("min_samples: at least 20");
  return Status::Ok();
}

Result<MagnetometerCalibration> CalibrateMagnetometer(const std::vector<Eigen::Vector3d>& mag,
                                                      const std::vector<Eigen::Vector3d>& accel,
                                                      const MagnetometerOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  for (const auto& [samples, what] : {std::pair{&mag, "magnetometer"}, std::pair{&accel, "accelerometer"}}) {
    for (std::size_t i = 0; i < samples->size(); ++i) {
      if (!(*samples)[i].allFinite()) {
        return Status::InvalidInput(std::string("the ") + what + "'s sample " + std::to_string(i + 1) +
                                    " is missing or not a number: the calibration needs every one");
      }
    }
  }
  if (mag.size() < options.min_samples) {
    return Status::InvalidInput(std::to_string(mag.size()) + " magnetometer samples are too few "
                                "for a calibration (at least " +
                                std::to_string(options.min_samples) + ")");
  }
  if (!accel.empty() && accel.size() != mag.size()) {
    return Status::InvalidInput("the accelerometer has " + std::to_string(accel.size()) +
                                " samples and the magnetometer " + std::to_string(mag.size()));
  }
  Result<Ellipsoid> start = AlgebraicFit(mag);
  if (!start.ok()) return start.status();
  MagnetometerCalibration out;
  out.samples = mag.size();
  const double f = options.field_strength.value_or(start->radius);
  out.field_strength = f;

  // Coverage, from the start's directions: a turn about one axis is refused before
  // the refinement, which it would leave ill-conditioned.
  for (const Eigen::Vector3d& m : mag) out.covered[CoverageSection(start->w * (m - start->offset))] = true;
  const auto covered = std::count(out.covered.begin(), out.covered.end(), true);
  out.coverage = static_cast<double>(covered) / kCoverageSections;
  if (out.coverage < options.min_coverage) {
    return Status::InvalidInput(text::Format(
        "the field directions reach %d of the sphere's %d equal-area sections (%.0f %%, at least "
        "%.0f %% needed): turn the sensor through more orientations, each side up in turn and "
        "about the vertical, not only on a table about one axis",
        static_cast<int>(covered), kCoverageSections, 100 * out.coverage, 100 * options.min_coverage));
  }

  // Refined on the field norm.
  Eigen::VectorXd p(9);
  p << start->offset, start->w(0, 0), start->w(1, 1), start->w(2, 2), start->w(0, 1), start->w(0, 2),
      start->w(1, 2);
  if (options.field_strength) p.tail<6>() *= f / start->radius;
  const auto residuals = [&](const Eigen::VectorXd& q) {
    const Eigen::Matrix3d w = Symmetric(q.data() + 3);
    const Eigen::Vector3d o = q.head<3>();
    Eigen::VectorXd r(static_cast<Eigen::Index>(mag.size()));
    for (std::size_t i = 0; i < mag.size(); ++i) r[static_cast<Eigen::Index>(i)] = (w * (mag[i] - o)).norm() - f;
    return r;
  };
  Eigen::VectorXd floor(9);
  floor << Eigen::Vector3d::Constant(f), Eigen::Matrix<double, 6, 1>::Constant(1);
  const LeastSquaresFit fit = LevenbergMarquardt(residuals, p, floor, 50);
  out.offset = fit.parameters.head<3>();
  out.soft_iron = Symmetric(fit.parameters.data() + 3);
  const Eigen::MatrixXd covariance = fit.Covariance();
  for (int i = 0; i < 3; ++i) out.offset_std_error[i] = std::sqrt(covariance(i, i));
  for (int i = 0; i < 6; ++i) out.soft_iron_std_error[i] = std::sqrt(covariance(3 + i, 3 + i));
  out.residual_rms = std::sqrt(fit.residual.squaredNorm() / static_cast<double>(mag.size()));
  std::vector<double> norms, raw_norms;
  for (const Eigen::Vector3d& m : mag) {
    norms.push_back((out.soft_iron * (m - out.offset)).norm());
    raw_norms.push_back(m.norm());
  }
  out.noise_rms = NormNoise(norms);
  double raw_mean = 0;
  for (double r : raw_norms) raw_mean += r / static_cast<double>(raw_norms.size());
  for (double r : raw_norms) out.raw_norm_rms += std::pow(r - raw_mean, 2) / static_cast<double>(raw_norms.size());
  out.raw_norm_rms = std::sqrt(out.raw_norm_rms);
  if (out.residual_rms > options.max_disturbance * out.noise_rms) {
    return Status::InvalidInput(text::Format(
        "the field's norm after the fit still varies by %.3g (RMS, %.2g %% of it), %.1f times its "
        "noise: the field was disturbed during the recording (steel, a motor or a magnet nearby, "
        "or a current); record again away from it",
        out.residual_rms, 100 * out.residual_rms / f, out.residual_rms / out.noise_rms));
  }

  // The rotation into the accelerometer's axes. A hand that holds the sensor
  // accelerates it back and forth, and its mean over a second is small where one
  // sample's is not: each field direction is paired with the specific force
  // averaged over the second about it (prefix sums), kept where that is near g.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs;  // f̂, ĥ
  const std::size_t half = std::max<std::size_t>(1, static_cast<std::size_t>(options.sample_rate_hz / 2));
  std::vector<Eigen::Vector3d> sum(accel.size() + 1, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < accel.size(); ++i) sum[i + 1] = sum[i] + accel[i];
  for (std::size_t i = half; i + half < accel.size(); ++i) {
    const Eigen::Vector3d f = (sum[i + half + 1] - sum[i - half]) / static_cast<double>(2 * half + 1);
    const double g = f.norm();
    if (std::abs(g - options.gravity_m_s2) > options.still_tolerance * options.gravity_m_s2) continue;
    pairs.push_back({f / g, (out.soft_iron * (mag[i] - out.offset)).normalized()});
  }
  out.aligned_samples = pairs.size();
  out.matrix = out.soft_iron;
  if (accel.empty()) {
    out.alignment_basis = "not estimated: no accelerometer readings";
  } else if (pairs.size() < std::max<std::size_t>(options.min_samples / 5, 4)) {
    out.alignment_basis = "not estimated: the accelerometer was near g for too few seconds (" +
                          std::to_string(pairs.size()) + " samples)";
  } else {
    // From the best of the 24 right-angle mountings, by the spread of f̂ · R ĥ.
    Eigen::Matrix3d r0 = Eigen::Matrix3d::Identity();
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Matrix3d& r : AxisRotations()) {
      double sum = 0, sum2 = 0;
      for (const auto& [fh, hh] : pairs) {
        const double c = fh.dot(r * hh);
        sum += c, sum2 += c * c;
      }
      const double n = static_cast<double>(pairs.size());
      if (const double spread = sum2 / n - std::pow(sum / n, 2); spread < best) best = spread, r0 = r;
    }
    const auto dip = [&](const Eigen::VectorXd& q) {
      const Eigen::Matrix3d r = Rotation(q.head<3>()) * r0;
      Eigen::VectorXd res(static_cast<Eigen::Index>(pairs.size()));
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        res[static_cast<Eigen::Index>(i)] = pairs[i].first.dot(r * pairs[i].second) - q[3];
      }
      return res;
    };
    Eigen::VectorXd q = Eigen::VectorXd::Zero(4);
    for (const auto& [fh, hh] : pairs) q[3] += fh.dot(r0 * hh) / static_cast<double>(pairs.size());
    const LeastSquaresFit rotation = LevenbergMarquardt(dip, q, Eigen::Vector4d::Constant(1), 50);
    if (!rotation.converged || !rotation.parameters.allFinite()) {
      return Status::InvalidInput(
          "the mounting into the accelerometer's axes did not converge: the recording's still "
          "orientations are too few or too alike; turn the sensor each side up in turn");
    }
    out.alignment = Rotation(rotation.parameters.head<3>()) * r0;
    out.matrix = out.alignment * out.soft_iron;
    out.alignment_basis = "the dip constraint over " + std::to_string(pairs.size()) +
                          " samples whose specific force, averaged over a second, is near g";
    const double c = std::clamp(rotation.parameters[3], -1.0, 1.0);
    out.inclination_deg = -std::asin(c) * kDeg;
    const Eigen::MatrixXd rc = rotation.Covariance();
    out.alignment_std_error_deg = Eigen::Vector3d(std::sqrt(rc(0, 0)), std::sqrt(rc(1, 1)),
                                                  std::sqrt(rc(2, 2))) * kDeg;
    out.inclination_std_error_deg = std::sqrt(rc(3, 3)) / std::sqrt(std::max(1e-12, 1 - c * c)) * kDeg;
  }
  return out;
}

}  // namespace imucal
