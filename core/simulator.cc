// Simulated recordings (six-position runs, long static recordings, rate-table
// sessions) of an IMU with a known error model.
#include "core/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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

// Where the rig stands: the local gravity and latitude (for the Earth's rate).
struct EarthAtRig {
  double latitude_deg = 0;
  double gravity_m_s2 = 0;
};

// The body's attitude (body to east-north-up) and its rate relative to the Earth
// at one instant.
struct Motion {
  Eigen::Matrix3d c_nb;
  Eigen::Vector3d rate_rad_s;  // body frame, relative to the Earth
};

// Bias instability as four first-order Gauss-Markov processes with correlation
// times a decade apart (3 s to 3000 s), whose summed Allan deviation is about flat
// between them; each has the variance that puts the sum's Allan deviation at
// 0.664·B at τ = 100 s (the exact Gauss-Markov Allan variance, summed).
class BiasInstability {
 public:
  BiasInstability(double b, double dt_s) {
    constexpr double kTimes[kProcesses] = {3, 30, 300, 3000};
    double unit_avar = 0;  // at τ = 100 s, for unit variance processes
    for (double t : kTimes) {
      const double r = 100 / t;
      unit_avar += (2 / r) * (1 - (3 - 4 * std::exp(-r) + std::exp(-2 * r)) / (2 * r));
    }
    const double variance = b == 0 ? 0 : std::pow(0.664 * b, 2) / unit_avar;
    for (int p = 0; p < kProcesses; ++p) {
      decay_[p] = std::exp(-dt_s / kTimes[p]);
      drive_[p] = std::sqrt(variance * (1 - decay_[p] * decay_[p]));
    }
  }
  double Next(std::normal_distribution<double>& normal, std::mt19937_64& rng) {
    if (drive_[0] == 0) return 0;  // no draws: recordings without B stay as they were
    double sum = 0;
    for (int p = 0; p < kProcesses; ++p) {
      state_[p] = decay_[p] * state_[p] + drive_[p] * normal(rng);
      sum += state_[p];
    }
    return sum;
  }

 private:
  static constexpr int kProcesses = 4;
  double decay_[kProcesses] = {}, drive_[kProcesses] = {}, state_[kProcesses] = {};
};

// A test recorded as one session: the bias walk goes on from one recording to
// the next, and the recordings share one clock (SampleTimeFine counts on).
struct Session {
  double clock_s = 0;  // the next recording's first sample time
  Eigen::Vector3d walk[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d last_mean[2];  // the walk's mean over the last recording
};

// Biases that do not change but as the error model says.
struct NoBiasChange {
  std::array<Eigen::Vector3d, 2> operator()(double) const {
    return {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  }
};

// One recording in the MT Manager layout (PacketCounter, SampleTimeFine, Acc,
// FreeAcc, Gyr, Mag, Euler) of `n` samples, the body moving as motion(t) says, the
// biases changed by bias_change(t) (accelerometer, gyroscope) besides. Without a
// session each recording's walk starts from zero on a clock of its own.
template <typename MotionAt, typename BiasAt = NoBiasChange>
XsensTable Record(const ImuErrorModel& imu, const EarthAtRig& earth, double rate_hz,
                  std::size_t n, const std::string& device_id, std::mt19937_64& rng,
                  Session* session, const MotionAt& motion, const BiasAt& bias_change = {}) {
  const double lat = earth.latitude_deg * kRadPerDeg;
  const Eigen::Vector3d gravity_n(0, 0, earth.gravity_m_s2);  // specific force at rest, ENU
  const Eigen::Vector3d earth_rate_n(0, kEarthRate_rad_s * std::cos(lat),
                                     kEarthRate_rad_s * std::sin(lat));
  const Eigen::Vector3d magnetic_n(0, 0.38, -0.92);  // normalised field, a.u.
  const double dt = 1 / rate_hz;
  const double sigma[2] = {imu.accel_noise_density * std::sqrt(rate_hz),
                           imu.gyro_noise_density * std::sqrt(rate_hz)};
  const double walk[2] = {imu.accel_bias_walk * std::sqrt(dt), imu.gyro_bias_walk * std::sqrt(dt)};
  const Eigen::Matrix3d gain[2] = {Eigen::Matrix3d::Identity() + imu.accel_m,
                                   Eigen::Matrix3d::Identity() + imu.gyro_m};
  const Eigen::Vector3d bias[2] = {imu.accel_bias_m_s2, imu.gyro_bias_rad_s};
  std::vector<BiasInstability> flicker;
  for (int s = 0; s < 2; ++s) {
    for (int a = 0; a < 3; ++a) {
      flicker.emplace_back(s == 0 ? imu.accel_bias_instability : imu.gyro_bias_instability, dt);
    }
  }
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);

  const char* names[17] = {"PacketCounter", "SampleTimeFine", "Acc_X", "Acc_Y", "Acc_Z",
                           "FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z",
                           "Mag_X", "Mag_Y", "Mag_Z", "Roll", "Pitch", "Yaw"};
  std::vector<XsensColumn> cols(17);
  for (int c = 0; c < 17; ++c) {
    cols[c].name = names[c];
    cols[c].decimals = c < 2 ? 0 : 6;
    cols[c].values.resize(n);
  }
  // A clock of its own starts within a second of power-on (drawn always, so that
  // the samples stay as they were).
  double tick0 = std::floor(unit(rng) * 1e4);
  Eigen::Vector3d drift[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d drift_sum[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (session) {
    tick0 = std::round(session->clock_s * 1e4);
    drift[0] = session->walk[0];
    drift[1] = session->walk[1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Motion m = motion(i * dt);
    const std::array<Eigen::Vector3d, 2> change = bias_change(i * dt);
    const Eigen::Vector3d truth[2] = {m.c_nb.transpose() * gravity_n,
                                      m.c_nb.transpose() * earth_rate_n + m.rate_rad_s};
    Eigen::Vector3d u[2];
    for (int s = 0; s < 2; ++s) {
      for (int a = 0; a < 3; ++a) drift[s][a] += walk[s] * normal(rng);
      drift_sum[s] += drift[s];
      u[s] = gain[s] * truth[s] + bias[s] + change[s] + drift[s];
      for (int a = 0; a < 3; ++a) {
        u[s][a] += sigma[s] * normal(rng) + flicker[3 * s + a].Next(normal, rng);
        if (unit(rng) < imu.spike_probability) {
          u[s][a] += (unit(rng) < 0.5 ? -1 : 1) * imu.spike_sigmas * sigma[s];
        }
      }
    }
    const Eigen::Vector3d free_acc = m.c_nb * u[0] - gravity_n;
    const Eigen::Vector3d mag_b = m.c_nb.transpose() * magnetic_n;
    const double roll = std::atan2(m.c_nb(2, 1), m.c_nb(2, 2)) / kRadPerDeg;
    const double pitch = -std::asin(m.c_nb(2, 0)) / kRadPerDeg;
    const double yaw = std::atan2(m.c_nb(1, 0), m.c_nb(0, 0)) / kRadPerDeg;
    const double row[17] = {double(i % 65536), std::fmod(tick0 + std::round(i * dt * 1e4),
                                                         4294967296.0),
                            u[0].x(), u[0].y(), u[0].z(), free_acc.x(), free_acc.y(),
                            free_acc.z(), u[1].x(), u[1].y(), u[1].z(),
                            mag_b.x() + 1e-3 * normal(rng), mag_b.y() + 1e-3 * normal(rng),
                            mag_b.z() + 1e-3 * normal(rng), roll, pitch, yaw};
    for (int c = 0; c < 17; ++c) cols[c].values[i] = row[c];
  }
  if (session) {
    for (int s = 0; s < 2; ++s) {
      session->walk[s] = drift[s];
      session->last_mean[s] = drift_sum[s] / double(n);
    }
    session->clock_s += n * dt;
  }
  XsensTable table;
  table.device_id = device_id;
  table.product_code = "MTi-SIM-6A8G4";
  table.update_rate_hz = rate_hz;
  table.columns = std::move(cols);
  return table;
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
  const EarthAtRig earth{sim.latitude_deg, sim.gravity_m_s2.value_or(
                                               NormalGravity(sim.latitude_deg, sim.height_m))};
  const std::size_t n = static_cast<std::size_t>(std::llround(sim.seconds * sim.rate_hz));
  std::array<int, 6> order = {0, 1, 2, 3, 4, 5};
  std::optional<Session> session;
  std::mt19937_64 session_rng(sim.seed * 1000003 + 991);
  if (sim.session_gap_s) {
    session.emplace();
    session->clock_s = std::floor(std::uniform_real_distribution<double>(0, 1e4)(session_rng));
    std::shuffle(order.begin(), order.end(), session_rng);
  }
  std::vector<SimulatedPose> poses(6);
  for (int index : order) {
    std::mt19937_64 rng(sim.seed * 1000003 + index);
    std::uniform_real_distribution<double> angle(0, 2 * kPi);
    SimulatedPose& pose = poses[index];
    pose.orientation = Orientation::FromIndex(index);
    const double heading = angle(rng);
    double tilt = sim.tilt_deg * kRadPerDeg, azimuth = angle(rng);
    if (sim.tilt_sd_deg > 0) {  // drawn only when asked: other runs keep their samples
      std::normal_distribution<double> level_error(0, sim.tilt_sd_deg * kRadPerDeg);
      const double east = tilt * std::cos(azimuth) + level_error(rng);
      const double north = tilt * std::sin(azimuth) + level_error(rng);
      tilt = std::hypot(east, north);
      azimuth = std::atan2(north, east);
    }
    const Eigen::Matrix3d c_nb = PoseAttitude(pose.orientation, heading, tilt, azimuth);
    const std::array<Eigen::Vector3d, 2> change =
        sim.temperature_c ? std::array<Eigen::Vector3d, 2>{sim.thermal.accel.Change(*sim.temperature_c),
                                                           sim.thermal.gyro.Change(*sim.temperature_c)}
                          : std::array<Eigen::Vector3d, 2>{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    pose.table = Record(
        imu, earth, sim.rate_hz, n, sim.device_id, rng, session ? &*session : nullptr,
        [&](double) { return Motion{c_nb, Eigen::Vector3d::Zero()}; },
        [&](double) { return change; });
    if (session) {
      pose.accel_walk_mean_m_s2 = session->last_mean[0];
      pose.gyro_walk_mean_rad_s = session->last_mean[1];
      // The cube is turned to the next pose while the walk goes on.
      std::normal_distribution<double> normal(0, std::sqrt(*sim.session_gap_s));
      for (int a = 0; a < 3; ++a) {
        session->walk[0][a] += imu.accel_bias_walk * normal(session_rng);
        session->walk[1][a] += imu.gyro_bias_walk * normal(session_rng);
      }
      session->clock_s += *sim.session_gap_s;
    }
    if (sim.temperature_c) {
      std::normal_distribution<double> noise(0, 0.05);
      XsensColumn reading{"Temperature", std::vector<double>(n), 4};
      for (double& t : reading.values) t = *sim.temperature_c + noise(rng);
      pose.table.columns.insert(pose.table.columns.begin() + 2, std::move(reading));
    }
  }
  return poses;
}

XsensTable SimulateStatic(const ImuErrorModel& imu, const StaticSimulation& sim) {
  const EarthAtRig earth{sim.latitude_deg, NormalGravity(sim.latitude_deg, 0)};
  std::mt19937_64 rng(sim.seed * 1000003 + 17);
  const Eigen::Matrix3d c_nb = PoseAttitude(sim.up, 0.3, 0, 0);
  return Record(imu, earth, sim.rate_hz,
                static_cast<std::size_t>(std::llround(sim.seconds * sim.rate_hz)), sim.device_id,
                rng, nullptr, [&](double) { return Motion{c_nb, Eigen::Vector3d::Zero()}; });
}

std::vector<SimulatedRateStep> SimulateRateTable(const ImuErrorModel& imu,
                                                 const RateTableSimulation& sim) {
  const EarthAtRig earth{sim.latitude_deg, NormalGravity(sim.latitude_deg, 0)};
  std::vector<double> rates;
  if (sim.static_step) rates.push_back(0);
  for (double r : sim.rates_deg_s) {
    rates.push_back(r);
    rates.push_back(-r);
  }
  std::vector<SimulatedRateStep> steps;
  std::optional<Session> session;
  if (sim.continuous_walk) session.emplace();
  for (int axis = 0; axis < 3; ++axis) {
    const Orientation up{axis, 1};
    double tilt = 0, azimuth = 0;
    if (sim.mount_tilt_sd_deg > 0) {  // drawn only when asked: other runs keep their samples
      std::mt19937_64 mount_rng(sim.seed * 1000003 + 77 + axis);
      std::normal_distribution<double> level_error(0, sim.mount_tilt_sd_deg * kRadPerDeg);
      const double east = level_error(mount_rng), north = level_error(mount_rng);
      tilt = std::hypot(east, north);
      azimuth = std::atan2(north, east);
    }
    const Eigen::Matrix3d c_nb0 = PoseAttitude(up, 0, tilt, azimuth);
    const Eigen::Vector3d up_body = c_nb0.transpose() * Eigen::Vector3d::UnitZ();
    for (double rate_deg_s : rates) {
      std::mt19937_64 rng(sim.seed * 1000003 + 100 * axis + steps.size());
      const double rate_rad_s = rate_deg_s * kRadPerDeg * (1 + sim.rate_error);
      // Whole turns, so that the horizontal Earth rate averages out.
      const double turn_s = rate_deg_s == 0 ? sim.seconds : 2 * kPi / std::abs(rate_rad_s);
      const double seconds = std::max(1.0, std::round(sim.seconds / turn_s)) * turn_s;
      SimulatedRateStep step{up, rate_deg_s, {}};
      step.table = Record(
          imu, earth, sim.rate_hz, static_cast<std::size_t>(std::llround(seconds * sim.rate_hz)),
          sim.device_id, rng, session ? &*session : nullptr, [&](double t) {
            const Eigen::Matrix3d turn =
                Eigen::AngleAxisd(rate_rad_s * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            return Motion{turn * c_nb0, rate_rad_s * up_body};
          });
      if (session) step.gyro_walk_mean_rad_s = session->last_mean[1];
      steps.push_back(std::move(step));
    }
  }
  return steps;
}

SimulatedMultiPosition SimulateMultiPosition(const MultiPositionSimulation& sim) {
  std::mt19937_64 rng(sim.seed * 1000003 + 29);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  const auto small = [&](double half_width) { return (2 * unit(rng) - 1) * half_width; };
  SimulatedMultiPosition out;
  // The truth: misalignment up to 10 mrad, scale within 2 %, biases near zero (SI)
  // or near the ADC's middle (counts).
  const double nominal[2] = {sim.counts ? 1 / 415.0 : 1.0, sim.counts ? 1 / 4770.0 : 1.0};
  const double zero = sim.counts ? 32768 : 0;
  const double bias_width[2] = {sim.counts ? 300 : 0.2, sim.counts ? 100 : 0.02};
  TedaldiTriad* truth[2] = {&out.accel_truth, &out.gyro_truth};
  for (int s = 0; s < 2; ++s) {
    const int angles = s == 0 ? 3 : 6;
    truth[s]->misalignment.clear();
    for (int k = 0; k < angles; ++k) truth[s]->misalignment.push_back(small(0.01));
    const double* m = truth[s]->misalignment.data();
    if (s == 0) {
      truth[s]->t << 1, -m[0], m[1], 0, 1, -m[2], 0, 0, 1;
    } else {
      truth[s]->t << 1, -m[0], m[1], m[2], 1, -m[3], -m[4], m[5], 1;
    }
    for (int a = 0; a < 3; ++a) {
      truth[s]->scale[a] = nominal[s] * (1 + small(0.02));
      truth[s]->bias[a] = zero + small(bias_width[s]);
    }
    truth[s]->correction.matrix = truth[s]->t * truth[s]->scale.asDiagonal();
    truth[s]->correction.offset = truth[s]->bias;
  }
  const Eigen::Matrix3d to_raw[2] = {out.accel_truth.correction.matrix.inverse(),
                                     out.gyro_truth.correction.matrix.inverse()};
  const double noise_raw[2] = {sim.accel_noise_m_s2 / nominal[0], sim.gyro_noise_rad_s / nominal[1]};
  const Eigen::Vector3d gravity_n(0, 0, sim.gravity_m_s2);
  const double dt = 1 / sim.rate_hz;
  TriaxialSeries* series[2] = {&out.accel, &out.gyro};
  out.accel.source = "accel";
  out.gyro.source = "gyro";
  double t = 0;
  const auto emit = [&](const Eigen::Matrix3d& c_nb, const Eigen::Vector3d& rate_b) {
    const Eigen::Vector3d truth_b[2] = {c_nb.transpose() * gravity_n, rate_b};
    for (int s = 0; s < 2; ++s) {
      Eigen::Vector3d r = to_raw[s] * truth_b[s] + truth[s]->bias;
      series[s]->time_s.push_back(t);
      for (int a = 0; a < 3; ++a) {
        double v = r[a] + noise_raw[s] * normal(rng);
        if (sim.counts) v = std::round(v);
        series[s]->axes[a].push_back(v);
      }
    }
    t += dt;
  };
  Eigen::Matrix3d c_nb = Eigen::Matrix3d::Identity();  // +z up
  const auto hold = [&](double seconds) {
    for (int i = 0; i < std::llround(seconds * sim.rate_hz); ++i) emit(c_nb, Eigen::Vector3d::Zero());
  };
  hold(sim.init_static_s);
  for (int pose = 0; pose < sim.poses; ++pose) {
    // A uniformly random orientation, reached by one rotation about a body axis
    // with a smooth (1 − cos) rate profile.
    const Eigen::Quaterniond target =
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::AngleAxisd turn(Eigen::Quaterniond(c_nb).conjugate() * target);
    const Eigen::Matrix3d start = c_nb;
    const int steps = static_cast<int>(std::llround(sim.move_s * sim.rate_hz));
    for (int i = 0; i < steps; ++i) {
      const double x = (i + 0.5) / steps;  // the middle of the step: the rate it holds
      const double rate = turn.angle() / sim.move_s * (1 - std::cos(2 * kPi * x));
      const double angle = turn.angle() * (x - std::sin(2 * kPi * x) / (2 * kPi));
      c_nb = start * Eigen::AngleAxisd(angle, turn.axis()).toRotationMatrix();
      emit(c_nb, rate * turn.axis());
    }
    c_nb = target.toRotationMatrix();
    hold(sim.pose_min_s + unit(rng) * (sim.pose_max_s - sim.pose_min_s));
  }
  return out;
}

ThermalTruth RandomThermalTruth(int order, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 1000003 + 41);
  std::uniform_real_distribution<double> unit(0, 1);
  // The size of each term 20 °C from the reference: a MEMS gyroscope's bias moves by
  // up to a few tenths of a deg/s over that, its accelerometer's by up to 0.1 m/s².
  constexpr double kGyro_rad_s[3] = {0.5 * kRadPerDeg, 0.1 * kRadPerDeg, 0.03 * kRadPerDeg};
  constexpr double kAccel_m_s2[3] = {0.1, 0.02, 0.006};
  ThermalTruth truth;
  for (ThermalModel* m : {&truth.accel, &truth.gyro}) {
    m->order = order;
    m->reference_temperature_c = 25;
    m->temperature_range_c = {-std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::infinity()};
  }
  for (int a = 0; a < 3; ++a) {
    for (int k = 1; k <= order; ++k) {
      const double size = (0.3 + 0.7 * unit(rng)) * (unit(rng) < 0.5 ? -1 : 1) / std::pow(20.0, k);
      truth.accel.coefficients[a].push_back(size * kAccel_m_s2[std::min(k, 3) - 1]);
      truth.gyro.coefficients[a].push_back(size * kGyro_rad_s[std::min(k, 3) - 1]);
    }
  }
  return truth;
}

XsensTable SimulateThermal(const ImuErrorModel& imu, const ThermalSimulation& sim) {
  const EarthAtRig earth{sim.latitude_deg, NormalGravity(sim.latitude_deg, 0)};
  std::mt19937_64 rng(sim.seed * 1000003 + 37);
  std::uniform_real_distribution<double> heading(0, 2 * kPi);
  const Eigen::Matrix3d c_nb = PoseAttitude(sim.up, heading(rng), 0, 0);
  const auto temperature = [&](double t) {
    return sim.end_c + (sim.start_c - sim.end_c) * std::exp(-t / sim.time_constant_s);
  };
  const std::size_t n = static_cast<std::size_t>(std::llround(sim.seconds * sim.rate_hz));
  XsensTable table = Record(
      imu, earth, sim.rate_hz, n, sim.device_id, rng, nullptr,
      [&](double) { return Motion{c_nb, Eigen::Vector3d::Zero()}; },
      [&](double t) {
        const double tc = temperature(t);
        return std::array<Eigen::Vector3d, 2>{sim.truth.accel.Change(tc), sim.truth.gyro.Change(tc)};
      });
  // The reading trails the true temperature as a first-order lag, with its noise.
  std::normal_distribution<double> normal(0, 1);
  XsensColumn reading{"Temperature", std::vector<double>(n), 4};
  const double dt = 1 / sim.rate_hz;
  double lagged = temperature(0);
  for (std::size_t i = 0; i < n; ++i) {
    lagged += sim.sensor_lag_s > 0 ? (temperature(i * dt) - lagged) * (1 - std::exp(-dt / sim.sensor_lag_s))
                                   : temperature(i * dt) - lagged;
    reading.values[i] = lagged + sim.sensor_noise_c * normal(rng);
  }
  table.columns.insert(table.columns.begin() + 2, std::move(reading));
  return table;
}

}  // namespace imucal
