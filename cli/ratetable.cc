// imucal ratetable: imucal run rate_table with the steps given as --step FILE:AXIS:RATE
// or a manifest file.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/run.h"
#include "core/messages.h"
#include "core/number_parse.h"
#include "domain/rate_table_manifest.h"

namespace imucal::cli {
namespace {

constexpr const char* kStepsUsage =
    "(--step FILE:AXIS:RATE_DEG_S [--step ...] | --manifest FILE)\n"
    "  --step: AXIS the IMU axis pointing up along the table axis (+x..-z); RATE_DEG_S the\n"
    "  commanded rate, positive counterclockwise seen from above, 0 for a static step.\n"
    "  --manifest: a file holding a JSON array of {file, axis, rate_deg_s} (as imucal\n"
    "  simulate --kind rate_table writes), its files found beside it. (imucal run\n"
    "  rate_table takes the array itself as --manifest, and the files as arguments.)";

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
  const RunKind& kind = RateTableKind();
  const OwnFields own = {"manifest"};
  Result<Args> args =
      Args::Parse(argc, argv, 0, KindFlags(kind, {{"step", true}, {"manifest", true}}, own));
  const std::string usage = KindUsage("ratetable", kind, kStepsUsage, own);
  if (!args.ok()) return Fail("ratetable", args.status().message() + "\n" + usage, 2);
  if (args->Has("help")) {
    std::cout << usage << "\n";
    return 0;
  }
  if (!args->positional().empty()) {
    return Fail("ratetable", "give the recordings with --step FILE:AXIS:RATE_DEG_S or "
                             "--manifest FILE\n" + usage, 2);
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
  if (step_args.empty()) return Fail("ratetable", "no steps\n" + usage, 2);
  // The steps as the kind's manifest field, naming each file as an upload does.
  nlohmann::json manifest = nlohmann::json::array();
  std::vector<std::string> files;
  for (const StepArg& step : step_args) {
    manifest.push_back({{"file", std::filesystem::path(step.path).filename().string()},
                        {"axis", Name(step.axis)},
                        {"rate_deg_s", step.rate_deg_s}});
    files.push_back(step.path);
  }
  return RunOnFiles("ratetable", kind, *args, {{"manifest", manifest.dump()}}, files);
}

}  // namespace imucal::cli
