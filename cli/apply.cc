// imucal apply: corrects a recording with a saved calibration (and its thermal model).
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"
#include "domain/calibration_json.h"
#include "domain/thermal_json.h"

namespace imucal::cli {

int Apply(int argc, char** argv) {
  constexpr const char* kApplyUsage =
      "usage: imucal apply --calibration RESULT.json [--out FILE] [--gyro-unit rad/s|deg/s]\n"
      "                    [--accel-unit m/s2|g] FILE\n"
      "writes FILE corrected (x = C (raw - b)) as an Xsens text export in SI units; when\n"
      "RESULT.json (a device's lookup) has a thermal model, each sample's reading first\n"
      "loses the biases' change since calibration_temperature_c, at its Temperature";
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"calibration", true}, {"out", true}, {"gyro-unit", true},
                                   {"accel-unit", true}, {"help", false}});
  if (!args.ok()) return Fail("apply", args.status().message() + "\n" + kApplyUsage, 2);
  if (args->Has("help")) {
    std::cout << kApplyUsage << "\n";
    return 0;
  }
  const std::optional<std::string> calibration_path = args->Get("calibration");
  if (!calibration_path || args->positional().size() != 1) {
    return Fail("apply", std::string("needs --calibration and one FILE\n") + kApplyUsage, 2);
  }
  Result<InputUnits> parsed_units = args->Units();
  if (!parsed_units.ok()) return Fail("apply", parsed_units.status().message(), 2);
  const InputUnits units = *parsed_units;
  Result<std::string> calibration_text = ReadFile(*calibration_path);
  if (!calibration_text.ok()) return Fail("apply", calibration_text.status().message());
  const nlohmann::json doc = nlohmann::json::parse(*calibration_text, nullptr, false);
  if (doc.is_discarded()) return Fail("apply", *calibration_path + ": not valid JSON");
  Result<SensorCorrections> corrections = CorrectionsFromJson(doc, *calibration_path);
  if (!corrections.ok()) return Fail("apply", corrections.status().message());

  const std::string& path = args->positional()[0];
  Result<std::string> content = ReadFile(path);
  if (!content.ok()) return Fail("apply", content.status().message());
  Result<Recording> recording = ReadXsensText(*content, path, units);
  if (!recording.ok()) return Fail("apply", recording.status().message());
  if (doc.contains("thermal") && doc["thermal"].is_object()) {
    const nlohmann::json& thermal = doc["thermal"];
    const auto model_of = [&thermal](const char* sensor) {
      return thermal.contains(sensor) ? thermal[sensor] : nlohmann::json();
    };
    Result<ThermalModel> accel = ThermalModelFromJson(model_of("accelerometer"));
    Result<ThermalModel> gyro = ThermalModelFromJson(model_of("gyroscope"));
    for (const Status& s : {accel.status(), gyro.status()}) {
      if (!s.ok()) return Fail("apply", *calibration_path + ": " + s.message());
    }
    const nlohmann::json& at = doc.value("calibration_temperature_c", nlohmann::json());
    if (!at.is_number()) {
      return Fail("apply", *calibration_path + ": a thermal model, but calibration_temperature_c "
                           "is missing or null: the biases' own temperature is unknown");
    }
    if (Status s = RemoveThermalChange(*accel, *gyro, at.get<double>(), &recording.value()); !s.ok()) {
      return Fail("apply", s.message());
    }
  }
  ApplyToRecording(corrections->accel, corrections->gyro, &recording.value());
  const std::string out = WriteXsensText(TableFromRecording(*recording), XsensFormat{});
  std::cerr << "imucal apply: wrote Acc_X..Gyr_Z corrected, and the time and Temperature "
               "columns the input had; its other columns (orientation, magnetometer, free "
               "acceleration, ...) are not carried over\n";
  if (auto out_path = args->Get("out")) {
    if (Status s = WriteFile(*out_path, out); !s.ok()) return Fail("apply", s.message());
  } else {
    std::cout << out;
  }
  return 0;
}

}  // namespace imucal::cli
