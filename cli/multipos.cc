// imucal multipos: multi-position calibration of one continuous recording.
#include <iostream>
#include <string>

#include "api/calibration_json.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/earth.h"
#include "core/multi_position.h"
#include "core/sensor_series.h"
#include "core/units.h"

namespace imucal::cli {
namespace {

constexpr const char* kMultiposUsage =
    "usage: imucal multipos --accel FILE --gyro FILE [--accel-unit counts|m/s2|g]\n"
    "                       [--gyro-unit counts|rad/s|deg/s] [--init-static-s S]\n"
    "                       [--gravity-m-s2 G | --latitude-deg X --height-m H] [--json]\n"
    "  FILE: a 't x y z' file (imu_tk's layout) or an Xsens export / CSV; one file may\n"
    "  serve both. The recording starts with S seconds still (default 50).";

// The factor to SI, and whether the unit is an SI one (a fitted scale far from 1
// then means the unit is wrong); "counts" is raw ADC output.
struct UnitChoice {
  double to_si = 1;
  bool si = false;
  std::string name;
};

Result<UnitChoice> ParseUnit(const std::optional<std::string>& given, Sensor sensor) {
  const std::string name = given.value_or(sensor == Sensor::kAccelerometer ? "m/s2" : "rad/s");
  if (name == "counts") return UnitChoice{1, false, name};
  if (sensor == Sensor::kAccelerometer) {
    Result<AccelUnit> u = ParseAccelUnit(name);
    if (!u.ok()) return Status::InvalidInput("--accel-unit: '" + name + "' is not one of counts, m/s2, g");
    return UnitChoice{ToSI(*u), true, name};
  }
  Result<GyroUnit> u = ParseGyroUnit(name);
  if (!u.ok()) return Status::InvalidInput("--gyro-unit: '" + name + "' is not one of counts, rad/s, deg/s");
  return UnitChoice{ToSI(*u), true, name};
}

}  // namespace

int MultiPosition(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"accel", true}, {"gyro", true}, {"accel-unit", true},
                                   {"gyro-unit", true}, {"init-static-s", true},
                                   {"gravity-m-s2", true}, {"latitude-deg", true},
                                   {"height-m", true}, {"json", false}, {"help", false}});
  if (!args.ok()) return Fail("multipos", args.status().message() + "\n" + kMultiposUsage, 2);
  if (args->Has("help")) {
    std::cout << kMultiposUsage << "\n";
    return 0;
  }
  const std::optional<std::string> accel_path = args->Get("accel"), gyro_path = args->Get("gyro");
  if (!accel_path || !gyro_path || !args->positional().empty()) {
    return Fail("multipos", std::string("needs --accel FILE and --gyro FILE\n") + kMultiposUsage, 2);
  }
  Result<UnitChoice> accel_unit = ParseUnit(args->Get("accel-unit"), Sensor::kAccelerometer);
  Result<UnitChoice> gyro_unit = ParseUnit(args->Get("gyro-unit"), Sensor::kGyroscope);
  MultiPositionOptions options;
  Result<double> init = args->Number("init-static-s", options.init_static_s);
  Result<double> latitude = args->Number("latitude-deg", 52.239);
  Result<double> height = args->Number("height-m", 0);
  Result<std::optional<double>> gravity = args->OptionalNumber("gravity-m-s2");
  for (const Status& s : {accel_unit.status(), gyro_unit.status(), init.status(),
                          latitude.status(), height.status(), gravity.status()}) {
    if (!s.ok()) return Fail("multipos", s.message(), 2);
  }
  if (*gravity && (args->Has("latitude-deg") || args->Has("height-m"))) {
    return Fail("multipos", "give --gravity-m-s2 or --latitude-deg/--height-m, not both", 2);
  }
  if (!(*init > 0)) return Fail("multipos", "--init-static-s must be positive", 2);
  options.init_static_s = *init;
  options.gravity_m_s2 = gravity->value_or(NormalGravity(*latitude, *height));
  options.accel_in_si = accel_unit->si;
  options.gyro_in_si = gyro_unit->si;

  const auto read = [](const std::string& path, Sensor sensor, double to_si) {
    return ReadPiecewise(path, [&](std::size_t size) {
      return SensorTextReader(path, sensor, to_si, size);
    });
  };
  Result<TriaxialSeries> accel = read(*accel_path, Sensor::kAccelerometer, accel_unit->to_si);
  if (!accel.ok()) return Fail("multipos", accel.status().message());
  Result<TriaxialSeries> gyro = read(*gyro_path, Sensor::kGyroscope, gyro_unit->to_si);
  if (!gyro.ok()) return Fail("multipos", gyro.status().message());
  Result<MultiPositionCalibration> cal = CalibrateMultiPosition(*accel, *gyro, options);
  if (!cal.ok()) return Fail("multipos", cal.status().message());
  // Converted to SI on reading, so the model's unit is SI unless counts were given.
  const std::string accel_name = accel_unit->si ? "m/s2" : "counts";
  const std::string gyro_name = gyro_unit->si ? "rad/s" : "counts";
  if (args->Has("json")) {
    std::cout << ToJson(*cal, accel_name, gyro_name).dump(2) << "\n";
  } else {
    std::cout << Report(*cal, accel_name, gyro_name);
  }
  return 0;
}

}  // namespace imucal::cli
