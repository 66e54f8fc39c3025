// imucal export: a saved calibration as PX4 or ArduPilot parameters, or with a
// saved Allan analysis as Kalibr's imu.yaml.
#include <algorithm>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "domain/exports.h"
#include "domain/run_kind.h"

namespace imucal::cli {
namespace {

constexpr const char* kExportUsage =
    "usage: imucal export --format px4|ardupilot|kalibr [--calibration RESULT.json]\n"
    "                     [--allan ALLAN.json] [--device ID]\n"
    "                     [--imu N] [--accel-id ID] [--gyro-id ID]\n"
    "  --imu, --accel-id, --gyro-id (px4, ardupilot): the IMU instance (0 the first) and\n"
    "  the sensors' device ids, as the vehicle reports them, which the file then sets.\n"
    "  RESULT.json: calibrate/multipos/ratetable --json output, or a lookup (GET\n"
    "  .../calibration), with its thermal model and noise when it has them (px4, ardupilot);\n"
    "  ALLAN.json: allan --json output (kalibr). Writes the file to stdout.";

Result<nlohmann::json> ReadJson(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text.ok()) return text.status();
  nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (!j.is_object()) return Status::InvalidInput(path + ": not a JSON object");
  return j;
}

// The device a saved result is of: a stored run's, else its recordings' DeviceId.
std::string DeviceOf(const nlohmann::json& result) {
  if (result.contains("device") && result["device"].is_string()) return result["device"];
  if (result.contains("device_id") && result["device_id"].is_string()) return result["device_id"];
  if (result.contains("positions") && result["positions"].is_array()) {
    for (const nlohmann::json& p : result["positions"]) {
      if (p.contains("device_id") && p["device_id"].is_string()) return p["device_id"];
    }
  }
  return "";
}

}  // namespace

int Export(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"format", true}, {"calibration", true}, {"allan", true},
                                   {"device", true}, {"imu", true}, {"accel-id", true},
                                   {"gyro-id", true}, {"help", false}});
  if (!args.ok()) return Fail("export", args.status().message() + "\n" + kExportUsage, 2);
  if (args->Has("help")) {
    std::cout << kExportUsage << "\n";
    return 0;
  }
  const std::optional<std::string> format_name = args->Get("format");
  if (!format_name || !args->positional().empty()) {
    return Fail("export", std::string("needs --format\n") + kExportUsage, 2);
  }
  Result<ExportFormat> format = ParseExportFormat(*format_name);
  if (!format.ok() || *format == ExportFormat::kJson || *format == ExportFormat::kCsv) {
    return Fail("export", "--format must be px4, ardupilot or kalibr", 2);
  }
  ExportTarget target;
  for (const std::string_view field : kExportTargetFields) {
    std::string flag(field);
    std::replace(flag.begin(), flag.end(), '_', '-');
    const std::optional<std::string> value = args->Get(flag);
    if (!value) continue;
    if (*format == ExportFormat::kKalibr) return Fail("export", "--" + flag + " is for px4 and ardupilot", 2);
    if (Status s = SetExportTarget(&target, field, *value); !s.ok()) {
      return Fail("export", "--" + flag + " " + s.message(), 2);
    }
  }
  nlohmann::json lookup = {{"device", args->Get("device").value_or("")}, {"noise", nullptr}};
  if (const auto path = args->Get("calibration")) {
    Result<nlohmann::json> cal = ReadJson(*path);
    if (!cal.ok()) return Fail("export", cal.status().message());
    if (lookup["device"] == "") lookup["device"] = DeviceOf(*cal);
    for (const char* sensor : {"accelerometer", "gyroscope"}) {
      if (!(*cal)[sensor].is_object() || !(*cal)[sensor]["correction"].is_object()) {
        return Fail("export", *path + ": no " + sensor + ".correction (not a calibration?)");
      }
      lookup[sensor] = (*cal)[sensor];
    }
    // A lookup's thermal model, noise and sources, or a result given a thermal model
    // (as `imucal apply` takes it), its biases measured at calibration_temperature_c.
    for (const char* part : {"thermal", "noise", "sources"}) {
      if (cal->contains(part) && !(*cal)[part].is_null()) lookup[part] = (*cal)[part];
    }
    if (lookup.contains("thermal") && !lookup.contains("sources")) {
      const nlohmann::json source = {{"run_id", *path}, {"kind", cal->value("kind", "?")},
                                     {"temperature_c", cal->value("calibration_temperature_c",
                                                                  nlohmann::json(nullptr))}};
      lookup["sources"] = {{"accelerometer", source}, {"gyroscope", source}};
    }
  } else if (*format != ExportFormat::kKalibr) {
    return Fail("export", "--format " + *format_name + " needs --calibration RESULT.json", 2);
  }
  if (const auto path = args->Get("allan")) {
    Result<nlohmann::json> allan = ReadJson(*path);
    if (!allan.ok()) return Fail("export", allan.status().message());
    if ((*allan)["kind"] != AllanKind().name()) return Fail("export", *path + ": not an allan --json result");
    if (lookup["device"] == "") lookup["device"] = DeviceOf(*allan);
    lookup["noise"] = NoiseSummary(*allan);
  }
  if (lookup["device"] == "") lookup["device"] = "unknown (give --device)";
  Result<Exported> out = ExportLookup(lookup, *format, target);
  if (!out.ok()) return Fail("export", out.status().message());
  std::cout << out->body;
  return 0;
}

}  // namespace imucal::cli
