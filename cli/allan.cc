// imucal allan: Allan deviation and noise terms of a long static recording.
#include <cmath>
#include <iostream>
#include <string>

#include "api/noise_json.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/allan.h"
#include "core/triaxial_reader.h"
#include "core/xsens_reader.h"

namespace imucal::cli {
namespace {

constexpr const char* kAllanUsage =
    "usage: imucal allan [--rate-hz R] [--gyro-unit rad/s|deg/s] [--accel-unit m/s2|g]\n"
    "                    [--triaxial accel|gyro] [--json] FILE\n"
    "  FILE: an Xsens text export or CSV with named columns; with --triaxial, one\n"
    "  sensor's 't x y z' file. The rate comes from the header or the time column\n"
    "  unless --rate-hz gives it.";

// A one-sensor "t x y z" file as a recording whose other sensor is missing.
Result<Recording> ReadTriaxial(const std::string& path, const std::string& sensor,
                               const InputUnits& units) {
  if (sensor != "accel" && sensor != "gyro") {
    return Status::InvalidInput("--triaxial: '" + sensor + "' is not one of accel, gyro");
  }
  const bool gyro = sensor == "gyro";
  const double to_si = gyro ? ToSI(units.gyro) : ToSI(units.accel);
  Result<TriaxialSeries> series = ReadPiecewise(path, [&](std::size_t size) {
    return TriaxialTextReader(path, to_si, size);
  });
  if (!series.ok()) return series.status();
  Recording r;
  r.source = path;
  r.time_s = std::move(series->time_s);
  for (int c = 0; c < kChannelCount; ++c) {
    const bool here = (c >= 3) == gyro;
    r.channels[c] = here ? std::move(series->axes[c % 3])
                         : std::vector<double>(r.time_s.size(), std::nan(""));
  }
  return r;
}

}  // namespace

int Allan(int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0,
                                  {{"rate-hz", true}, {"gyro-unit", true}, {"accel-unit", true},
                                   {"triaxial", true}, {"json", false}, {"help", false}});
  if (!args.ok()) return Fail("allan", args.status().message() + "\n" + kAllanUsage, 2);
  if (args->Has("help")) {
    std::cout << kAllanUsage << "\n";
    return 0;
  }
  if (args->positional().size() != 1) {
    return Fail("allan", std::string("give one recording\n") + kAllanUsage, 2);
  }
  Result<InputUnits> units = args->Units();
  Result<std::optional<double>> rate_hz = args->OptionalNumber("rate-hz");
  for (const Status& s : {units.status(), rate_hz.status()}) {
    if (!s.ok()) return Fail("allan", s.message(), 2);
  }
  if (*rate_hz && !(**rate_hz > 0)) return Fail("allan", "--rate-hz must be positive", 2);
  const std::string& path = args->positional().front();
  const std::optional<std::string> triaxial = args->Get("triaxial");
  // The times are read only to find the rate where neither --rate-hz nor the
  // header gives it.
  const ReadColumns columns = {
      .time = *rate_hz ? ReadColumns::Time::kSkip : ReadColumns::Time::kWithoutRate,
      .temperature = false};
  Result<Recording> recording = triaxial ? ReadTriaxial(path, *triaxial, *units)
                                         : ReadRecording(path, *units, columns);
  if (!recording.ok()) return Fail("allan", recording.status().message());
  Result<double> tau0 = *rate_hz ? Result<double>(1 / **rate_hz) : SampleInterval(*recording);
  if (!tau0.ok()) return Fail("allan", tau0.status().message() + " (--rate-hz)");
  Result<RecordingAllan> allan = AnalyzeRecordingAllan(std::move(recording.value()), *tau0);
  if (!allan.ok()) return Fail("allan", allan.status().message());
  if (args->Has("json")) {
    std::cout << ToJson(*allan).dump(2) << "\n";
  } else {
    std::cout << Report(*allan);
  }
  return 0;
}

}  // namespace imucal::cli
