// Simulated IMU recordings with known errors: the truth that estimator tests compare with.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/multi_position.h"
#include "core/orientation.h"
#include "core/status.h"
#include "core/thermal.h"
#include "core/triaxial_reader.h"
#include "core/xsens_writer.h"

namespace imucal {

// The errors of one simulated IMU. Measured u = (I + M) x + b + drift + noise + spikes,
// x the true specific force (m/s²) or angular rate (rad/s) in the body frame.
struct ImuErrorModel {
  Eigen::Vector3d accel_bias_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d accel_m = Eigen::Matrix3d::Zero();  // scale factors on the diagonal
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_m = Eigen::Matrix3d::Zero();
  double accel_noise_density = 0;  // white noise, m/s²/√Hz
  double gyro_noise_density = 0;   // white noise, rad/s/√Hz
  double accel_bias_walk = 0;      // bias random walk, m/s²/√s (slow drift)
  double gyro_bias_walk = 0;       // bias random walk, rad/s/√s
  // Bias instability B (flicker-like: Allan deviation about 0.664·B from ~5 s to
  // ~5000 s): m/s² and rad/s.
  double accel_bias_instability = 0;
  double gyro_bias_instability = 0;
  double spike_probability = 0;    // per sample and channel
  double spike_sigmas = 40;        // spike size in units of the white-noise σ
};

// kMems: errors of a consumer/industrial MEMS IMU (Xsens MTi class): gyro scale
// factor not observable from Earth rate. kTactical: a tactical-grade IMU whose
// gyro noise is low enough for the Earth-rate scale-factor test.
enum class ImuGrade { kMems, kTactical };
Result<ImuGrade> ParseImuGrade(std::string_view name);  // "mems", "tactical"
std::string_view Name(ImuGrade grade);

// Draws biases, scale factors and misalignments uniformly within the grade's
// ranges, with the grade's noise figures. Deterministic for a given seed.
ImuErrorModel RandomErrorModel(ImuGrade grade, std::uint64_t seed);

// A thermal run's truth: each sensor's Δb(T) (core/thermal.h), about 25 °C and not
// clamped to a range.
struct ThermalTruth {
  ThermalModel accel, gyro;
};

struct SixPositionSimulation {
  double seconds = 60;       // per pose
  double rate_hz = 100;
  double latitude_deg = 52.239;
  double height_m = 0;
  std::optional<double> gravity_m_s2;  // default: WGS-84 normal gravity
  double tilt_deg = 0;       // fixture error: each pose tilted by this angle, random azimuth
  double tilt_sd_deg = 0;    // and by a normal angle of this deviation about each level axis
  std::uint64_t seed = 1;
  std::string device_id = "SIM00001";
  // The IMU's temperature during the test: the files get a Temperature column
  // (0.05 °C noise) and the biases move by `thermal`'s Δb at it.
  std::optional<double> temperature_c;
  ThermalTruth thermal;
  // The test as one session, seconds between poses: the poses are recorded in a
  // random order, the bias walk goes on from pose to pose (and through the gaps),
  // and SampleTimeFine is one clock. Absent: each pose's walk starts from zero on a
  // clock of its own.
  std::optional<double> session_gap_s;
};

struct SimulatedPose {
  Orientation orientation;
  XsensTable table;  // MT Manager layout: PacketCounter, SampleTimeFine, Acc, FreeAcc, Gyr, Mag, Euler
  // The bias walk's mean over this pose's samples (zero but in a session): the
  // test's true bias is the model's plus the poses' mean of these.
  Eigen::Vector3d accel_walk_mean_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_walk_mean_rad_s = Eigen::Vector3d::Zero();
};

// Six static poses (+x, -x, +y, -y, +z, -z up), each at a random heading.
std::vector<SimulatedPose> SimulateSixPosition(const ImuErrorModel& imu,
                                               const SixPositionSimulation& sim);

// A long static recording, for the Allan deviation.
struct StaticSimulation {
  double seconds = 3 * 3600;
  double rate_hz = 100;
  Orientation up{2, 1};  // the body axis pointing up
  double latitude_deg = 52.239;
  std::uint64_t seed = 1;
  std::string device_id = "SIM00001";
};
XsensTable SimulateStatic(const ImuErrorModel& imu, const StaticSimulation& sim);

// A rate-table session: for each of +x, +y, +z up, a static step (when asked) and
// each rate in both directions, each step a whole number of turns near `seconds`.
struct RateTableSimulation {
  std::vector<double> rates_deg_s = {30, 100};
  bool static_step = true;
  double seconds = 36;  // per step
  double rate_hz = 100;
  double latitude_deg = 52.239;
  // The reference's errors: the table turns at (1 + rate_error) times the
  // commanded rate, and each axis's mounting is tilted from the table's axis by a
  // normal angle of this deviation about each perpendicular (drawn per axis).
  double rate_error = 0;
  double mount_tilt_sd_deg = 0;
  // The session as one recording's time: the bias walk goes on from step to step
  // (steps back to back). Otherwise each step's walk starts from zero.
  bool continuous_walk = false;
  std::uint64_t seed = 1;
  std::string device_id = "SIM00001";
};
struct SimulatedRateStep {
  Orientation axis;   // up along the table axis
  double rate_deg_s;  // commanded, counterclockwise seen from above
  XsensTable table;
  Eigen::Vector3d gyro_walk_mean_rad_s = Eigen::Vector3d::Zero();  // as SimulatedPose's
};
std::vector<SimulatedRateStep> SimulateRateTable(const ImuErrorModel& imu,
                                                 const RateTableSimulation& sim);

// Coefficients of order `order`, each term the size a MEMS IMU's has (a few tenths
// of a deg/s and up to 0.1 m/s² 20 °C from the reference), signs at random.
ThermalTruth RandomThermalTruth(int order, std::uint64_t seed);

// A warm-up held still: the true temperature goes from start_c towards end_c as
// end − (end − start) e^(−t/θ), the biases follow `truth`, and the recorded
// Temperature column trails it as a first-order lag with its own noise.
struct ThermalSimulation {
  double seconds = 3600;
  double rate_hz = 100;
  double start_c = -10, end_c = 35;
  double time_constant_s = 900;  // θ of the warm-up
  double sensor_lag_s = 5;       // of the temperature reading
  double sensor_noise_c = 0.05;  // per reading
  ThermalTruth truth;
  Orientation up{2, 1};
  double latitude_deg = 52.239;
  std::uint64_t seed = 1;
  std::string device_id = "SIM00001";
};
XsensTable SimulateThermal(const ImuErrorModel& imu, const ThermalSimulation& sim);

// One continuous multi-position recording (the method of core/multi_position.h):
// an initial static period with +z up, then poses at random orientations, each
// still for a random time, joined by smooth rotations about the IMU's centre. The
// sensors follow the Tedaldi model a = T K (r − b) with the truth drawn at random,
// in SI or as 16-bit ADC counts (an Xsens MTi: about 415 counts per m/s², 4770 per
// rad/s, zero near 32768; counts are rounded to whole numbers).
struct MultiPositionSimulation {
  int poses = 30;
  double init_static_s = 50;
  double pose_min_s = 4, pose_max_s = 10;  // each pose held still
  double move_s = 2;                       // each rotation between poses
  double rate_hz = 100;
  double gravity_m_s2 = kStandardGravity_m_s2;
  bool counts = false;
  double accel_noise_m_s2 = 0.01;   // white noise per sample
  double gyro_noise_rad_s = 0.003;
  std::uint64_t seed = 1;
};
struct SimulatedMultiPosition {
  TriaxialSeries accel, gyro;          // raw, time in seconds
  TedaldiTriad accel_truth, gyro_truth;  // t, scale, bias, misalignment set
};
SimulatedMultiPosition SimulateMultiPosition(const MultiPositionSimulation& sim);

}  // namespace imucal
