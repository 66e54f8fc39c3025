// imucal thermal: each bias's change with temperature from one still warm-up.
#include <iostream>
#include <string>

#include "api/thermal_json.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/thermal.h"
#include "core/xsens_reader.h"

namespace imucal::cli {
namespace {

constexpr const char* kThermalUsage =
    "usage: imucal thermal [--order 1..5|auto] [--reference-temperature-c T]\n"
    "                      [--temperature-lag-s S] [--bin-width-c W]\n"
    "                      [--gyro-unit rad/s|deg/s] [--accel-unit m/s2|g] [--json] FILE\n"
    "  FILE: an Xsens text export (or CSV with named columns) with a Temperature column,\n"
    "  the IMU still in one orientation while its temperature changes by 10 °C or more.\n"
    "  --order: of the polynomial (default 3; auto: the one of 1-5 with the smallest BIC);\n"
    "  --reference-temperature-c: where the change is zero (default: the middle of the\n"
    "  range); --temperature-lag-s: the reading's lag (default: estimated when the\n"
    "  recording heats and cools by 5 °C each, else none).";

}  // namespace

int Thermal(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"order", true}, {"reference-temperature-c", true},
                                   {"temperature-lag-s", true}, {"bin-width-c", true},
                                   {"gyro-unit", true}, {"accel-unit", true}, {"json", false},
                                   {"help", false}});
  if (!args.ok()) return Fail("thermal", args.status().message() + "\n" + kThermalUsage, 2);
  if (args->Has("help")) {
    std::cout << kThermalUsage << "\n";
    return 0;
  }
  if (args->positional().size() != 1) return Fail("thermal", std::string("give one recording\n") + kThermalUsage, 2);
  ThermalOptions options;
  const std::string order = args->Get("order").value_or("3");
  if (order == "auto") {
    options.order = std::nullopt;
  } else if (order.size() == 1 && order[0] >= '1' && order[0] <= '5') {
    options.order = order[0] - '0';
  } else {
    return Fail("thermal", "--order must be 1, 2, 3, 4, 5 or auto", 2);
  }
  Result<InputUnits> units = args->Units();
  Result<std::optional<double>> reference = args->OptionalNumber("reference-temperature-c");
  Result<std::optional<double>> lag = args->OptionalNumber("temperature-lag-s");
  Result<double> width = args->Number("bin-width-c", options.bin_width_c);
  for (const Status& s : {units.status(), reference.status(), lag.status(), width.status()}) {
    if (!s.ok()) return Fail("thermal", s.message(), 2);
  }
  if (*lag && !(**lag >= 0 && **lag <= 3600)) return Fail("thermal", "--temperature-lag-s must be in 0..3600", 2);
  if (!(*width >= 0.05 && *width <= 5)) return Fail("thermal", "--bin-width-c must be in 0.05..5", 2);
  options.reference_temperature_c = *reference;
  options.temperature_lag_s = *lag;
  options.bin_width_c = *width;
  const std::string& path = args->positional().front();
  Result<Recording> recording = ReadRecording(path, *units);
  if (!recording.ok()) return Fail("thermal", recording.status().message());
  Result<ThermalCalibration> fit = FitThermal(*recording, options);
  if (!fit.ok()) return Fail("thermal", fit.status().message());
  if (args->Has("json")) {
    std::cout << ToJson(*fit).dump(2) << "\n";
  } else {
    std::cout << Report(*fit);
  }
  return 0;
}

}  // namespace imucal::cli
