// Simulation of six-position runs with a known IMU error model.
#include "core/simulator.h"

#include <cmath>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "core/earth.h"
#include "core/units.h"

namespace imucal {
namespace {

struct GradeRanges {
  double accel_bias, accel_scale, accel_misalignment;
  double gyro_bias, gyro_scale, gyro_misalignment;
  double accel_noise_density, gyro_noise_density, accel_bias_walk, gyro_bias_walk;
};

// Half-widths of the uniform draws and the noise figures of each grade.
GradeRanges Ranges(ImuGrade grade) {
  if (grade == ImuGrade::kTactical) {
    return {0.01, 5e-4, 5e-4,                // 1 mg, 500 ppm, 0.5 mrad
            5e-6, 1e-3, 5e-4,                // 1 deg/h, 1000 ppm, 0.5 mrad
            5e-4, 1.5e-5, 2e-6, 1e-8};      // 50 ug/rtHz, 0.05 deg/rth
  }
  return {0.05, 3e-3, 5e-3,                  // 5 mg, 3000 ppm, 5 mrad
          5e-3, 5e-3, 5e-3,                  // 0.3 deg/s, 5000 ppm, 5 mrad
          6e-4, 1.75e-4, 2e-5, 3e-6};        // 60 ug/rtHz, 0.01 deg/s/rtHz
}

Eigen::Vector3d Uniform3(std::mt19937_64& rng, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  return {u(rng), u(rng), u(rng)};
}

Eigen::Matrix3d UniformM(std::mt19937_64& rng, double scale, double misalignment) {
  Eigen::Matrix3d m;
  std::uniform_real_distribution<double> s(-scale, scale), k(-misalignment, misalignment);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = i == j ? s(rng) : k(rng);
  }
  return m;
}

// Body-to-local-level (east, north, up) rotation of a pose.
Eigen::Matrix3d PoseAttitude(Orientation o, double heading_rad, double tilt_rad,
                             double tilt_azimuth_rad) {
  Eigen::Vector3d up_body = Eigen::Vector3d::Zero();
  up_body[o.axis] = o.sign;
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(up_body, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d tilt_axis(std::cos(tilt_azimuth_rad), std::sin(tilt_azimuth_rad), 0);
  return Eigen::AngleAxisd(tilt_rad, tilt_axis).toRotationMatrix() *
         Eigen::AngleAxisd(heading_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * level;
}

}  // namespace

Result<ImuGrade> ParseImuGrade(std::string_view name) {
  if (name == "mems") return ImuGrade::kMems;
  if (name == "tactical") return ImuGrade::kTactical;
  return Status::InvalidInput("grade '" + std::string(name) + "' is not one of mems, tactical");
}

std::string_view Name(ImuGrade grade) { return grade == ImuGrade::kTactical ? "tactical" : "mems"; }

ImuErrorModel RandomErrorModel(ImuGrade grade, std::uint64_t seed) {
  const GradeRanges r = Ranges(grade);
  std::mt19937_64 rng(seed);
  ImuErrorModel m;
  m.accel_bias_m_s2 = Uniform3(rng, r.accel_bias);
  m.accel_m = UniformM(rng, r.accel_scale, r.accel_misalignment);
  m.gyro_bias_rad_s = Uniform3(rng, r.gyro_bias);
  m.gyro_m = UniformM(rng, r.gyro_scale, r.gyro_misalignment);
  m.accel_noise_density = r.accel_noise_density;
  m.gyro_noise_density = r.gyro_noise_density;
  m.accel_bias_walk = r.accel_bias_walk;
  m.gyro_bias_walk = r.gyro_bias_walk;
  m.spike_probability = 5e-4;
  return m;
}

std::vector<SimulatedPose> SimulateSixPosition(const ImuErrorModel& imu,
                                               const SixPositionSimulation& sim) {
  const double g = sim.gravity_m_s2.value_or(NormalGravity(sim.latitude_deg, sim.height_m));
  const double lat = sim.latitude_deg * kRadPerDeg;
  const Eigen::Vector3d gravity_n(0, 0, g);  // specific force at rest, east-north-up
  const Eigen::Vector3d earth_rate_n(0, kEarthRate_rad_s * std::cos(lat),
                                     kEarthRate_rad_s * std::sin(lat));
  const Eigen::Vector3d magnetic_n(0, 0.38, -0.92);  // normalised field, a.u.
  const std::size_t n = static_cast<std::size_t>(std::llround(sim.seconds * sim.rate_hz));
  const double dt = 1 / sim.rate_hz;
  const double sigma[2] = {imu.accel_noise_density * std::sqrt(sim.rate_hz),
                           imu.gyro_noise_density * std::sqrt(sim.rate_hz)};
  const double walk[2] = {imu.accel_bias_walk * std::sqrt(dt), imu.gyro_bias_walk * std::sqrt(dt)};
  const Eigen::Matrix3d gain[2] = {Eigen::Matrix3d::Identity() + imu.accel_m,
                                   Eigen::Matrix3d::Identity() + imu.gyro_m};
  const Eigen::Vector3d bias[2] = {imu.accel_bias_m_s2, imu.gyro_bias_rad_s};

  std::vector<SimulatedPose> poses;
  for (int index = 0; index < 6; ++index) {
    std::mt19937_64 rng(sim.seed * 1000003 + index);
    std::uniform_real_distribution<double> angle(0, 2 * kPi);
    std::normal_distribution<double> normal(0, 1);
    std::uniform_real_distribution<double> unit(0, 1);
    SimulatedPose pose;
    pose.orientation = Orientation::FromIndex(index);
    const Eigen::Matrix3d c_nb =
        PoseAttitude(pose.orientation, angle(rng), sim.tilt_deg * kRadPerDeg, angle(rng));
    const Eigen::Vector3d truth[2] = {c_nb.transpose() * gravity_n,
                                      c_nb.transpose() * earth_rate_n};
    const Eigen::Vector3d mag_b = c_nb.transpose() * magnetic_n;
    const double roll = std::atan2(c_nb(2, 1), c_nb(2, 2)) / kRadPerDeg;
    const double pitch = -std::asin(c_nb(2, 0)) / kRadPerDeg;
    const double yaw = std::atan2(c_nb(1, 0), c_nb(0, 0)) / kRadPerDeg;

    const char* names[17] = {"PacketCounter", "SampleTimeFine", "Acc_X", "Acc_Y", "Acc_Z",
                             "FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z",
                             "Mag_X", "Mag_Y", "Mag_Z", "Roll", "Pitch", "Yaw"};
    std::vector<XsensColumn> cols(17);
    for (int c = 0; c < 17; ++c) {
      cols[c].name = names[c];
      cols[c].decimals = c < 2 ? 0 : 6;
      cols[c].values.resize(n);
    }
    const double tick0 = std::floor(unit(rng) * 1e8);
    Eigen::Vector3d drift[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector3d u[2];
      for (int s = 0; s < 2; ++s) {
        for (int a = 0; a < 3; ++a) drift[s][a] += walk[s] * normal(rng);
        u[s] = gain[s] * truth[s] + bias[s] + drift[s];
        for (int a = 0; a < 3; ++a) {
          u[s][a] += sigma[s] * normal(rng);
          if (unit(rng) < imu.spike_probability) {
            u[s][a] += (unit(rng) < 0.5 ? -1 : 1) * imu.spike_sigmas * sigma[s];
          }
        }
      }
      const Eigen::Vector3d free_acc = c_nb * u[0] - gravity_n;
      const double row[17] = {double(i % 65536), std::fmod(tick0 + std::round(i * dt * 1e4),
                                                           4294967296.0),
                              u[0].x(), u[0].y(), u[0].z(), free_acc.x(), free_acc.y(),
                              free_acc.z(), u[1].x(), u[1].y(), u[1].z(),
                              mag_b.x() + 1e-3 * normal(rng), mag_b.y() + 1e-3 * normal(rng),
                              mag_b.z() + 1e-3 * normal(rng), roll, pitch, yaw};
      for (int c = 0; c < 17; ++c) cols[c].values[i] = row[c];
    }
    pose.table.device_id = sim.device_id;
    pose.table.product_code = "MTi-SIM-6A8G4";
    pose.table.update_rate_hz = sim.rate_hz;
    pose.table.columns = std::move(cols);
    poses.push_back(std::move(pose));
  }
  return poses;
}

}  // namespace imucal
