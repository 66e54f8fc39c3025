// imucal drift: run-to-run statistics over saved `imucal calibrate --json` results.
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "domain/calibration_json.h"

namespace imucal::cli {

int Drift(int argc, char** argv) {
  constexpr const char* kDriftUsage =
      "usage: imucal drift [--json] [--accel-bias-tol-m-s2 X] [--accel-scale-tol X]\n"
      "                    [--gyro-bias-tol-rad-s X] [--gyro-scale-tol X] RESULT.json...";
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"json", false}, {"help", false},
                                   {"accel-bias-tol-m-s2", true}, {"accel-scale-tol", true},
                                   {"gyro-bias-tol-rad-s", true}, {"gyro-scale-tol", true}});
  if (!args.ok()) return Fail("drift", args.status().message() + "\n" + kDriftUsage, 2);
  if (args->Has("help")) {
    std::cout << kDriftUsage << "\n";
    return 0;
  }
  DriftOptions options;
  for (auto [flag, target] :
       {std::pair{"accel-bias-tol-m-s2", &options.accel_bias_tolerance_m_s2},
        std::pair{"accel-scale-tol", &options.accel_scale_factor_tolerance},
        std::pair{"gyro-bias-tol-rad-s", &options.gyro_bias_tolerance_rad_s},
        std::pair{"gyro-scale-tol", &options.gyro_scale_factor_tolerance}}) {
    Result<double> v = args->Number(flag, *target);
    if (!v.ok()) return Fail("drift", v.status().message(), 2);
    *target = *v;
  }
  std::vector<RunParameters> runs;
  for (const std::string& path : args->positional()) {
    Result<std::string> content = ReadFile(path);
    if (!content.ok()) return Fail("drift", content.status().message());
    const nlohmann::json doc = nlohmann::json::parse(*content, nullptr, false);
    if (doc.is_discarded()) return Fail("drift", path + ": not valid JSON");
    Result<RunParameters> run = RunParametersFromJson(doc, path);
    if (!run.ok()) return Fail("drift", run.status().message());
    runs.push_back(std::move(run.value()));
  }
  Result<RunToRun> drift = ComputeRunToRun(std::move(runs), options);
  if (!drift.ok()) return Fail("drift", drift.status().message());
  std::cout << (args->Has("json") ? ToJson(*drift).dump(2) + "\n" : Report(*drift));
  return 0;
}

}  // namespace imucal::cli
