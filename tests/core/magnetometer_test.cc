// The magnetometer calibration on simulated recordings with known hard iron, soft
// iron and mounting, turned as PX4's and ArduPilot's guides ask (each side up in
// turn, turned about the vertical) by a hand that shakes: checked on held-out
// orientations it never saw.
#include "core/magnetometer.h"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace imucal {
namespace {

constexpr double kPiRad = std::numbers::pi, kG = 9.80665;

// The local field and gravity's specific force in a world frame, z up: a field of
// strength `f` dipping `inclination_deg` below the horizontal, towards +x.
struct World {
  double f = 1, inclination_deg = 67;
  Eigen::Vector3d Field() const {
    const double i = inclination_deg * kPiRad / 180;
    return f * Eigen::Vector3d(std::cos(i), 0, -std::sin(i));
  }
};

// The sensor's errors: raw = soft (mount h) + hard + noise.
struct Magnetometer {
  Eigen::Matrix3d soft, mount;
  Eigen::Vector3d hard;
  double noise;  // per sample and axis, as a share of the field
};

Magnetometer RandomMagnetometer(std::mt19937_64& rng, const World& w) {
  std::uniform_real_distribution<double> u(-1, 1);
  Magnetometer m;
  // Symmetric soft iron, eigenvalues within 0.75 to 1.25 (25 %).
  const Eigen::Matrix3d q = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  m.soft = q * Eigen::Vector3d(1 + 0.25 * u(rng), 1 + 0.25 * u(rng), 1 + 0.25 * u(rng)).asDiagonal() *
           q.transpose();
  const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  m.mount = Eigen::AngleAxisd(1.5 * kPiRad / 180, axis).toRotationMatrix();
  m.hard = 0.9 * w.f * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  m.noise = 1e-3;
  return m;
}

struct Turned {
  std::vector<Eigen::Vector3d> mag, accel;
};

// Body-to-world attitudes: each of the six sides up in turn, turned once about the
// vertical in 30 s at 100 Hz, rolled and pitched a few degrees by the hand, with a
// tenth of a second of swing between sides; or only the first side (a turntable).
std::vector<Eigen::Matrix3d> GuidedTurns(std::mt19937_64& rng, bool all_sides) {
  const Eigen::Matrix3d up[6] = {
      Eigen::Matrix3d::Identity(),
      Eigen::AngleAxisd(kPiRad, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::AngleAxisd(kPiRad / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::AngleAxisd(-kPiRad / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::AngleAxisd(kPiRad / 2, Eigen::Vector3d::UnitY()).toRotationMatrix(),
      Eigen::AngleAxisd(-kPiRad / 2, Eigen::Vector3d::UnitY()).toRotationMatrix()};
  std::normal_distribution<double> wobble(0, 3 * kPiRad / 180);
  std::vector<Eigen::Matrix3d> path;
  for (int side = 0; side < (all_sides ? 6 : 1); ++side) {
    double roll = 0, pitch = 0;
    for (int k = 0; k < 3000; ++k) {
      roll = 0.99 * roll + 0.1 * wobble(rng);
      pitch = 0.99 * pitch + 0.1 * wobble(rng);
      const double yaw = 2 * kPiRad * k / 3000;
      path.push_back(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                     Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * up[side]);
    }
  }
  return path;
}

// The readings along `path` at 100 Hz, with a hand's accelerations: it holds the
// sensor within a centimetre or two, moving it on each axis as three sinusoids of
// 0.3 to 2 Hz, random in phase, about 0.3 m/s² RMS in all.
Turned Record(const std::vector<Eigen::Matrix3d>& path, const Magnetometer& m, const World& w,
                 std::mt19937_64& rng) {
  std::normal_distribution<double> unit;
  std::uniform_real_distribution<double> frequency(0.3, 2), phase(0, 2 * kPiRad);
  double hz[3][3], at[3][3];
  for (int a = 0; a < 3; ++a) {
    for (int k = 0; k < 3; ++k) hz[a][k] = frequency(rng), at[a][k] = phase(rng);
  }
  Turned r;
  double t = 0;
  for (const Eigen::Matrix3d& c : path) {
    Eigen::Vector3d hand;
    for (int a = 0; a < 3; ++a) {
      hand[a] = 0;
      for (int k = 0; k < 3; ++k) hand[a] += 0.1 * std::sin(2 * kPiRad * hz[a][k] * t + at[a][k]);
    }
    t += 0.01;
    const Eigen::Vector3d h = c.transpose() * w.Field();
    r.mag.push_back(m.soft * (m.mount * h) + m.hard +
                    m.noise * w.f * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    r.accel.push_back(c.transpose() * (Eigen::Vector3d(0, 0, kG) + hand) +
                      0.01 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
  }
  return r;
}

TEST(MagnetometerTest, RecoversHardAndSoftIronAndTheMountingOnHeldOutOrientations) {
  const World w;
  double worst_norm = 0, worst_offset = 0, worst_angle_deg = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const Magnetometer truth = RandomMagnetometer(rng, w);
    const Turned r = Record(GuidedTurns(rng, true), truth, w, rng);
    Result<MagnetometerCalibration> cal = CalibrateMagnetometer(r.mag, r.accel, {});
    ASSERT_TRUE(cal.ok()) << "seed " << seed << ": " << cal.status().message();
    worst_offset = std::max(worst_offset, (cal->offset - truth.hard).norm() / w.f);
    for (int k = 0; k < 200; ++k) {  // held out: orientations uniformly at random
      const Eigen::Matrix3d c = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
      const Eigen::Vector3d h = c.transpose() * w.Field();
      const Eigen::Vector3d m = cal->matrix * (truth.soft * (truth.mount * h) + truth.hard - cal->offset);
      worst_norm = std::max(worst_norm, std::abs(m.norm() / cal->field_strength - 1));
      worst_angle_deg = std::max(worst_angle_deg, std::acos(std::min(1.0, m.normalized().dot(h.normalized()))) * 180 / kPiRad);
    }
    ASSERT_TRUE(cal->inclination_deg);
    EXPECT_NEAR(*cal->inclination_deg, w.inclination_deg, 0.25) << "seed " << seed;
    std::printf("seed %llu: coverage %.2f, residual %.2e, noise %.2e, inclination %.3f\n",
                static_cast<unsigned long long>(seed), cal->coverage, cal->residual_rms, cal->noise_rms,
                *cal->inclination_deg);
  }
  std::printf("worst: norm %.2e, offset %.2e of F, direction %.3f deg\n", worst_norm, worst_offset,
              worst_angle_deg);
  EXPECT_LT(worst_norm, 1e-3);
  EXPECT_LT(worst_offset, 1e-3);
  EXPECT_LT(worst_angle_deg, 0.25);
}

// An external compass mounted turned by right angles (yaw 90°, then upside down)
// and off by a degree: the fit starts from the nearest right-angle mounting. Without
// the accelerometer no mounting is estimated, and the result says so.
TEST(MagnetometerTest, ARightAngleMountingIsFoundAndNoneWithoutTheAccelerometer) {
  const World w;
  std::mt19937_64 rng(9);
  Magnetometer truth = RandomMagnetometer(rng, w);
  truth.mount = truth.mount * Eigen::AngleAxisd(kPiRad / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                Eigen::AngleAxisd(kPiRad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Turned r = Record(GuidedTurns(rng, true), truth, w, rng);
  Result<MagnetometerCalibration> cal = CalibrateMagnetometer(r.mag, r.accel, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  double worst_deg = 0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Matrix3d c = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const Eigen::Vector3d h = c.transpose() * w.Field();
    const Eigen::Vector3d m = cal->matrix * (truth.soft * (truth.mount * h) + truth.hard - cal->offset);
    worst_deg = std::max(worst_deg, std::acos(std::min(1.0, m.normalized().dot(h.normalized()))) * 180 / kPiRad);
  }
  EXPECT_LT(worst_deg, 0.25);
  EXPECT_NE(cal->alignment_basis.find("the dip constraint"), std::string::npos) << cal->alignment_basis;
  cal = CalibrateMagnetometer(r.mag, {}, {});
  ASSERT_TRUE(cal.ok());
  EXPECT_EQ(cal->alignment_basis, "not estimated: no accelerometer readings");
  EXPECT_FALSE(cal->inclination_deg.has_value());
}

TEST(MagnetometerTest, ATurnOnATableIsRefusedForItsCoverage) {
  const World w;
  std::mt19937_64 rng(5);
  const Magnetometer truth = RandomMagnetometer(rng, w);
  const Turned r = Record(GuidedTurns(rng, false), truth, w, rng);
  Result<MagnetometerCalibration> cal = CalibrateMagnetometer(r.mag, r.accel, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("equal-area sections"), std::string::npos) << cal.status().message();
  EXPECT_NE(cal.status().message().find("not only on a table about one axis"), std::string::npos);
}

// A magnet carried past for ten seconds: the norm after the fit varies beyond the
// noise, and the recording is refused for it; too few samples are refused too.
TEST(MagnetometerTest, ADisturbedFieldAndTooFewSamplesAreRefused) {
  const World w;
  std::mt19937_64 rng(6);
  const Magnetometer truth = RandomMagnetometer(rng, w);
  Turned r = Record(GuidedTurns(rng, true), truth, w, rng);
  for (std::size_t i = 4000; i < 5000; ++i) {
    r.mag[i] += 0.05 * w.f * std::sin(kPiRad * static_cast<double>(i - 4000) / 1000) * Eigen::Vector3d(1, 0.5, -0.3);
  }
  Result<MagnetometerCalibration> cal = CalibrateMagnetometer(r.mag, r.accel, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("the field was disturbed during the recording"), std::string::npos)
      << cal.status().message();
  r.accel[777].x() = std::nan("");
  cal = CalibrateMagnetometer(r.mag, r.accel, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_EQ(cal.status().message(),
            "the accelerometer's sample 778 is missing or not a number: the calibration needs every one");
  const std::vector<Eigen::Vector3d> few(r.mag.begin(), r.mag.begin() + 100);
  cal = CalibrateMagnetometer(few, {}, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_EQ(cal.status().message(),
            "100 magnetometer samples are too few for a calibration (at least 500)");
}

}  // namespace
}  // namespace imucal
