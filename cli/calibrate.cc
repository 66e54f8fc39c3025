// imucal calibrate: six-position calibration of recordings on disk.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "api/calibration_json.h"
#include "api/rfc3339.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/six_position.h"
#include "core/position_summary.h"

namespace imucal::cli {
namespace {

constexpr const char* kCalibrateUsage =
    "usage: imucal calibrate [--mode standard|seed] [--latitude-deg X] [--height-m H]\n"
    "                        [--gravity-m-s2 G] [--gyro-unit rad/s|deg/s] [--accel-unit m/s2|g]\n"
    "                        [--outlier-threshold Z] [--recorded-at RFC3339] [--json]\n"
    "                        [LABEL=]FILE...   (six files; LABEL +x..-z is checked)";

}  // namespace

int Calibrate(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"mode", true}, {"latitude-deg", true}, {"height-m", true},
                                   {"gravity-m-s2", true}, {"gyro-unit", true},
                                   {"accel-unit", true}, {"outlier-threshold", true},
                                   {"recorded-at", true}, {"json", false}, {"help", false}});
  if (!args.ok()) return Fail("calibrate", args.status().message() + "\n" + kCalibrateUsage, 2);
  if (args->Has("help")) {
    std::cout << kCalibrateUsage << "\n";
    return 0;
  }
  if (args->positional().empty()) return Fail("calibrate", std::string("no files\n") + kCalibrateUsage, 2);

  SixPositionOptions options;
  SummaryOptions summary_options;
  if (auto mode = args->Get("mode")) {
    Result<Mode> m = ParseMode(*mode);
    if (!m.ok()) return Fail("calibrate", m.status().message(), 2);
    options.mode = *m;
  }
  Result<InputUnits> parsed_units = args->Units();
  if (!parsed_units.ok()) return Fail("calibrate", parsed_units.status().message(), 2);
  const InputUnits units = *parsed_units;
  Result<double> latitude = args->Number("latitude-deg", options.latitude_deg);
  Result<double> height = args->Number("height-m", options.height_m);
  Result<std::optional<double>> gravity = args->OptionalNumber("gravity-m-s2");
  Result<double> threshold = args->Number("outlier-threshold", summary_options.outlier_threshold);
  for (const Status& s : {latitude.status(), height.status(), gravity.status(), threshold.status()}) {
    if (!s.ok()) return Fail("calibrate", s.message(), 2);
  }
  options.latitude_deg = *latitude;
  options.height_m = *height;
  options.gravity_m_s2 = *gravity;
  summary_options.outlier_threshold = *threshold;
  std::optional<std::string> recorded_at = args->Get("recorded-at");
  if (recorded_at) {
    Result<double> t = ParseRfc3339(*recorded_at);
    if (!t.ok()) return Fail("calibrate", "--recorded-at: " + t.status().message(), 2);
  }

  // Labels first, so that a usage error costs no reading.
  std::vector<std::pair<std::string, std::optional<Orientation>>> paths;
  for (const std::string& arg : args->positional()) {
    const std::size_t eq = arg.find('=');
    if (eq == std::string::npos) {
      paths.emplace_back(arg, std::nullopt);
      continue;
    }
    const std::optional<Orientation> label = ParseOrientation(arg.substr(0, eq));
    if (!label) {
      return Fail("calibrate",
                  "'" + arg + "': the label before '=' must be one of +x -x +y -y +z -z", 2);
    }
    paths.emplace_back(arg.substr(eq + 1), label);
  }
  Result<std::vector<PositionSummary>> positions = SummarizeRecordings(
      paths.size(),
      [&](std::size_t i, ReadColumns columns) { return ReadRecording(paths[i].first, units, columns); },
      summary_options);
  if (!positions.ok()) return Fail("calibrate", positions.status().message());
  for (std::size_t i = 0; i < paths.size(); ++i) (*positions)[i].label = paths[i].second;
  Result<SixPositionCalibration> calibration = CalibrateSixPosition(std::move(positions.value()), options);
  if (!calibration.ok()) return Fail("calibrate", calibration.status().message());

  if (args->Has("json")) {
    nlohmann::json j = ToJson(*calibration);
    if (recorded_at) j["recorded_at"] = *recorded_at;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << Report(*calibration);
  }
  return 0;
}

}  // namespace imucal::cli
