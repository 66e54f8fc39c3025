// imucal ratetable: gyroscope calibration from rate-table recordings.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "api/noise_json.h"
#include "api/rate_table_manifest.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/rate_table.h"
#include "core/text_scan.h"

namespace imucal::cli {
namespace {

constexpr const char* kRateTableUsage =
    "usage: imucal ratetable (--step FILE:AXIS:RATE_DEG_S [--step ...] | --manifest FILE)\n"
    "                        [--latitude-deg X] [--gyro-unit rad/s|deg/s] [--accel-unit m/s2|g]\n"
    "                        [--outlier-threshold Z] [--json]\n"
    "  AXIS: the IMU axis pointing up along the table axis (+x..-z); RATE_DEG_S: the\n"
    "  commanded rate, positive counterclockwise seen from above, 0 for a static step.\n"
    "  --manifest: a JSON array of {file, axis, rate_deg_s} (as imucal simulate --kind\n"
    "  rate_table writes), its files found beside it.";

struct StepArg {
  std::string path;
  Orientation axis;
  double rate_deg_s;
};

// FILE:AXIS:RATE, split at the last two colons (a path may hold colons).
Result<StepArg> ParseStep(const std::string& arg) {
  const std::size_t second = arg.rfind(':');
  const std::size_t first = second == std::string::npos || second == 0
                                ? std::string::npos
                                : arg.rfind(':', second - 1);
  if (first == std::string::npos) {
    return Status::InvalidInput("--step " + text::Quote(arg) + ": expected FILE:AXIS:RATE_DEG_S");
  }
  StepArg step;
  step.path = arg.substr(0, first);
  const std::optional<Orientation> axis = ParseOrientation(arg.substr(first + 1, second - first - 1));
  if (!axis) {
    return Status::InvalidInput("--step " + text::Quote(arg) + ": the axis must be one of +x -x "
                                "+y -y +z -z");
  }
  step.axis = *axis;
  if (!text::ParseDouble(arg.substr(second + 1), &step.rate_deg_s)) {
    return Status::InvalidInput("--step " + text::Quote(arg) + ": the rate " +
                                text::Quote(arg.substr(second + 1)) + " is not a number");
  }
  return step;
}

// The steps a manifest file names, their paths taken relative to its folder.
Result<std::vector<StepArg>> ReadManifest(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  Result<std::vector<RateTableManifestEntry>> entries =
      ParseRateTableManifest(*text, path + ": manifest");
  if (!entries.ok()) return entries.status();
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<StepArg> steps;
  for (const RateTableManifestEntry& e : *entries) {
    steps.push_back({(folder / e.file).string(), e.axis, e.rate_deg_s});
  }
  return steps;
}

}  // namespace

int RateTable(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"step", true}, {"manifest", true}, {"latitude-deg", true}, {"gyro-unit", true},
                                   {"accel-unit", true}, {"outlier-threshold", true},
                                   {"json", false}, {"help", false}});
  if (!args.ok()) return Fail("ratetable", args.status().message() + "\n" + kRateTableUsage, 2);
  if (args->Has("help")) {
    std::cout << kRateTableUsage << "\n";
    return 0;
  }
  if (!args->positional().empty()) {
    return Fail("ratetable",
                std::string("give the recordings with --step FILE:AXIS:RATE_DEG_S or --manifest "
                            "FILE\n") + kRateTableUsage,
                2);
  }
  std::vector<StepArg> step_args;
  for (const std::string& s : args->All("step")) {
    Result<StepArg> step = ParseStep(s);
    if (!step.ok()) return Fail("ratetable", step.status().message(), 2);
    step_args.push_back(*step);
  }
  if (const std::optional<std::string> manifest = args->Get("manifest")) {
    if (!step_args.empty()) return Fail("ratetable", "give --step or --manifest, not both", 2);
    Result<std::vector<StepArg>> listed = ReadManifest(*manifest);
    if (!listed.ok()) return Fail("ratetable", listed.status().message(), 2);
    step_args = std::move(listed.value());
  }
  if (step_args.empty()) return Fail("ratetable", std::string("no steps\n") + kRateTableUsage, 2);
  RateTableOptions options;
  SummaryOptions summary;
  Result<InputUnits> units = args->Units();
  Result<double> latitude = args->Number("latitude-deg", options.latitude_deg);
  Result<double> threshold = args->Number("outlier-threshold", summary.outlier_threshold);
  for (const Status& s : {units.status(), latitude.status(), threshold.status()}) {
    if (!s.ok()) return Fail("ratetable", s.message(), 2);
  }
  options.latitude_deg = *latitude;
  summary.outlier_threshold = *threshold;

  Result<std::vector<PositionSummary>> summaries = SummarizeRecordings(
      step_args.size(),
      [&](std::size_t i, ReadColumns columns) { return ReadRecording(step_args[i].path, *units, columns); },
      RateStepSummaryOptions(summary));
  if (!summaries.ok()) return Fail("ratetable", summaries.status().message());
  std::vector<RateStep> steps;
  for (std::size_t i = 0; i < step_args.size(); ++i) {
    steps.push_back({(*summaries)[i], step_args[i].axis, step_args[i].rate_deg_s * kRadPerDeg});
  }
  Result<RateTableCalibration> cal = CalibrateRateTable(steps, options);
  if (!cal.ok()) return Fail("ratetable", cal.status().message());
  if (args->Has("json")) {
    std::cout << ToJson(*cal, options.latitude_deg).dump(2) << "\n";
  } else {
    std::cout << Report(*cal);
  }
  return 0;
}

}  // namespace imucal::cli
