// The calibration a device applies, exported for flight stacks and estimators
// (PX4, ArduPilot, Kalibr), and a device's history as CSV.
//
// Conventions, checked against each project's own code and documentation:
//  - PX4 (v1.12 and later, src/lib/sensor_calibration): corrected = (raw −
//    CAL_ACCn_xOFF) ⊙ CAL_ACCn_xSCALE, offsets in m/s²; gyroscope raw − CAL_GYROn_xOFF
//    (rad/s), no gyroscope scale; QGroundControl's parameter file (tab-separated
//    vehicle id, component id, name, value, type 9 = float).
//  - ArduPilot (4.x, AP_InertialSensor_Backend::_rotate_and_correct_accel): the
//    offset INS_ACCOFFS_x is subtracted first, then INS_ACCSCAL_x multiplies;
//    gyroscope raw − INS_GYROFFS_x; Mission Planner's NAME,VALUE parameter file.
//  - Thermal compensation: PX4's TemperatureCompensation.cpp (TC_A*, TC_G*) and
//    ArduPilot's AP_InertialSensor_tempcal.cpp (INS_TCAL1_*, fixed 35 °C reference),
//    both subtracted before the offsets (exports.cc says how each is derived).
//  - Kalibr (imu.yaml of its IMU noise model wiki page): accelerometer_noise_density
//    (m/s²/√Hz), accelerometer_random_walk (m/s³/√Hz), gyroscope_noise_density
//    (rad/s/√Hz), gyroscope_random_walk (rad/s²/√Hz), rostopic, update_rate (Hz).
// Neither autopilot has misalignment parameters: their scale is the diagonal of C,
// and the export says how large the dropped off-diagonal terms are.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/status.h"
#include "domain/store.h"

namespace imucal {

enum class ExportFormat { kJson, kPx4, kArduPilot, kKalibr, kCsv };
Result<ExportFormat> ParseExportFormat(std::string_view name);  // json, px4, ardupilot, kalibr, csv
std::string_view Name(ExportFormat format);

// The name a download of `format` for device `serial` is saved under: what each
// tool loads (QGroundControl ".params", Mission Planner ".parm"); "" for json.
std::string DownloadName(const std::string& serial, ExportFormat format);

struct Exported {
  std::string body;
  std::string content_type;
};

// An Allan run's noise terms: {update_rate_hz, channels {Acc_X…Gyr_Z: {random_walk,
// bias_instability, rate_random_walk (SI, null where not resolved), unit}}}.
nlohmann::json NoiseSummary(const nlohmann::json& allan);

// Which of a vehicle's sensors an autopilot's file is for: the IMU instance whose
// parameters it sets (0 the first: PX4's CAL_ACC0_*, ArduPilot's INS_ACCOFFS_*), and
// the sensors' device ids, which both stacks match a calibration to (as the vehicle
// reports them: 24 bits of bus type, bus, address and device type). The lookup's
// ?imu=, ?accel_id= and ?gyro_id=.
struct ExportTarget {
  int imu = 0;
  std::optional<std::uint32_t> accel_id, gyro_id;
};
// Its fields as the front ends take them: the lookup's query parameters, and
// `imucal export`'s flags (with '-' for '_').
inline constexpr const char* kExportTargetFields[] = {"imu", "accel_id", "gyro_id"};
// Sets `field` (one of kExportTargetFields) from its text. kInvalidInput saying what
// it must be: imu 0 to 2 (both stacks number three), an id 0 to 16777215 (24 bits,
// and exact in the float MAVLink carries parameters in).
Status SetExportTarget(ExportTarget* target, std::string_view field, std::string_view text);

// px4, ardupilot or kalibr from a lookup document ({device, accelerometer {bias,
// correction, unit}, gyroscope {bias, correction, unit}, noise: NoiseSummary or
// null, thermal: {accelerometer, gyroscope} models or null, sources}); the
// autopilots' files carry their thermal compensation when the lookup has models.
// Errors (kInvalidInput): a calibration in ADC counts for an autopilot (they apply
// offsets in SI units), a thermal model of order above 3 or whose biases' run has
// no temperature_c, no Allan run or an unresolved term for Kalibr. `target` is
// for the autopilots' files only.
Result<Exported> ExportLookup(const nlohmann::json& lookup, ExportFormat format,
                              const ExportTarget& target = {});

// RFC 4180 CSV, one row per run (newest first, as given): run_id, kind,
// recorded_at, uploaded_at, status, released, mode, the accelerometer's bias and
// scale factor and the gyroscope's per axis (empty where the run has none), then
// reject_reason, operator, rig, notes.
std::string HistoryCsv(const std::vector<StoredRun>& runs);

}  // namespace imucal
