// Magnetometer calibration from one recording turned through many orientations:
// the hard-iron offset, the soft-iron matrix and the rotation into the
// accelerometer's axes, with their standard errors and the recording's quality.
//
// Model: raw = A (R h) + o + noise, h the local field in the accelerometer's axes,
// R the magnetometer's mounting, A the soft iron (and the sensor's own scale and
// non-orthogonality), o the hard iron. The correction m = matrix (raw − offset),
// matrix = R̂ Ŵ, gives h back.
//
// Estimators:
//  1. An algebraic start: the quadric x'Ax + 2b'x = 1 fitted by linear least
//     squares to the samples less their mean (so that the origin is inside the
//     ellipsoid and the constant is far from zero); its centre is the offset and
//     the symmetric square root of its normalised shape the soft iron.
//  2. Refined by Levenberg-Marquardt on the field norm: Σ (|W (raw − o)| − F)², W
//     symmetric (9 parameters with o). With noise isotropic and small against F
//     this is the maximum-likelihood ellipsoid (Vasconcelos, Elkaim, Silvestre,
//     Oliveira, Cardeira, "Geometric approach to strapdown magnetometer
//     calibration in sensor frame", IEEE Trans. Aerospace and Electronic Systems
//     47(2), 2011), where the algebraic fit alone is biased by the noise.
//  3. The rotation R from the dip-angle constraint (Li, Li, "Magnetometer
//     calibration using inertial sensors", IEEE Sensors Journal 12(8), 2012): in a
//     still orientation the angle between the specific force f and the field is
//     fixed, so f̂ · R ĥ = −sin(inclination), f̂ the specific force averaged over a
//     second (a hand's accelerations average out; one sample's tilt f̂ by degrees),
//     where its norm is near g; Levenberg-Marquardt over R (a rotation vector) and
//     the constant, from the best of the 24 right-angle mountings.
// F, the corrected field's norm, is the geometric mean of the ellipsoid's
// semi-axes (so that W has unit determinant) unless given.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/status.h"

namespace imucal {

// The sphere in equal-area sections: kCoverageBands bands of equal height in
// z (Archimedes: equal area) times kCoverageSectors of longitude.
inline constexpr int kCoverageBands = 6, kCoverageSectors = 12;
inline constexpr int kCoverageSections = kCoverageBands * kCoverageSectors;

struct MagnetometerOptions {
  std::optional<double> field_strength;  // F in the input unit, when known
  double sample_rate_hz = 100;  // sets the second the specific force is averaged over
  double gravity_m_s2 = 9.80665;
  double still_tolerance = 0.05;  // that mean within this share of g: used for the rotation
  std::size_t min_samples = 500;
  double min_coverage = 0.4;      // share of the sections the field directions reach
  double max_disturbance = 3;     // norm residual RMS over its noise RMS
  Status Check() const;           // field_strength > 0, sample_rate_hz 0 to 1e5, min_samples >= 20
};

struct MagnetometerCalibration {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  // m = matrix (raw − offset)
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();      // input unit
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();  // Ŵ, symmetric
  Eigen::Matrix3d alignment = Eigen::Matrix3d::Identity();  // R̂: magnetometer to accelerometer
  std::string alignment_basis;  // how R̂ was estimated, or why not (then R̂ = I)
  double field_strength = 0;  // F, input unit
  std::optional<double> inclination_deg;  // measured: below the horizontal, + down
  // Standard errors: offset (input unit), soft iron (xx, yy, zz, xy, xz, yz;
  // dimensionless), the alignment's rotation vector (deg) and the inclination (deg).
  Eigen::Vector3d offset_std_error = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 1> soft_iron_std_error = Eigen::Matrix<double, 6, 1>::Zero();
  std::optional<Eigen::Vector3d> alignment_std_error_deg;
  std::optional<double> inclination_std_error_deg;
  double residual_rms = 0;  // of |m| − F, input unit
  double noise_rms = 0;     // of one sample's norm, from successive differences
  double raw_norm_rms = 0;  // of |raw| − mean |raw|: the spread before the correction
  std::array<bool, kCoverageSections> covered{};
  double coverage = 0;  // share of sections covered
  std::size_t samples = 0, aligned_samples = 0;
};

// `accel` may be empty (no rotation is then estimated: alignment I, and
// alignment_basis says why); otherwise one per magnetometer sample, m/s². Errors
// (kInvalidInput), each with its reason: options out of range, a sample not a
// number, too few samples, a coverage below min_coverage, a field disturbed during
// the recording, a fit that is no ellipsoid, a mounting that does not converge.
Result<MagnetometerCalibration> CalibrateMagnetometer(const std::vector<Eigen::Vector3d>& mag,
                                                      const std::vector<Eigen::Vector3d>& accel,
                                                      const MagnetometerOptions& options);

// The section (0 .. kCoverageSections − 1) a direction falls in.
int CoverageSection(const Eigen::Vector3d& direction);

}  // namespace imucal
