// imucal simulate: writes a six-position run of an IMU with known errors, and the truth.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <random>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "core/earth.h"
#include "core/simulator.h"

namespace imucal::cli {
namespace {

constexpr const char* kUsage =
    "usage: imucal simulate --out DIR [--seed N] [--seconds S] [--rate-hz R]\n"
    "                       [--grade mems|tactical] [--latitude-deg X] [--height-m H]\n"
    "                       [--gravity-m-s2 G] [--tilt-deg T] [--device-id ID]\n"
    "                       [--delimiter tab|space|comma|semicolon] [--header long|short]\n"
    "                       [--names shuffled|seed] [--prefix P]\n"
    "writes six Xsens text exports (one per pose) and truth.json into DIR";

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json Mat(const Eigen::Matrix3d& m) {
  return {Vec(m.row(0).transpose()), Vec(m.row(1).transpose()), Vec(m.row(2).transpose())};
}

// The seed's listing order: z up, z down, y up, y down, x up, x down.
std::string SeedName(Orientation o) {
  const int order = 2 * (2 - o.axis) + (o.sign > 0 ? 1 : 2);
  return std::to_string(order) + "_" + static_cast<char>('x' + o.axis) +
         (o.sign > 0 ? "_up" : "_down") + ".txt";
}

}  // namespace

int Simulate(int argc, char** argv) {
  Result<Args> args = Args::Parse(
      argc, argv, 0,
      {{"out", true}, {"seed", true}, {"seconds", true}, {"rate-hz", true}, {"grade", true},
       {"latitude-deg", true}, {"height-m", true}, {"gravity-m-s2", true}, {"tilt-deg", true},
       {"device-id", true}, {"delimiter", true}, {"header", true}, {"names", true},
       {"prefix", true}, {"help", false}});
  if (!args.ok()) return Fail("simulate", args.status().message() + "\n" + kUsage, 2);
  if (args->Has("help")) {
    std::cout << kUsage << "\n";
    return 0;
  }
  const std::optional<std::string> out = args->Get("out");
  if (!out || !args->positional().empty()) return Fail("simulate", kUsage, 2);

  SixPositionSimulation sim;
  Result<double> seed = args->Number("seed", 1);
  Result<double> seconds = args->Number("seconds", sim.seconds);
  Result<double> rate = args->Number("rate-hz", sim.rate_hz);
  Result<double> latitude = args->Number("latitude-deg", sim.latitude_deg);
  Result<double> height = args->Number("height-m", sim.height_m);
  Result<std::optional<double>> gravity = args->OptionalNumber("gravity-m-s2");
  Result<double> tilt = args->Number("tilt-deg", sim.tilt_deg);
  for (const Status& s : {seed.status(), seconds.status(), rate.status(), latitude.status(),
                          height.status(), gravity.status(), tilt.status()}) {
    if (!s.ok()) return Fail("simulate", s.message(), 2);
  }
  if (!(*seed >= 0) || *seed != std::floor(*seed)) {
    return Fail("simulate", "--seed must be a whole number >= 0", 2);
  }
  if (!(*seconds > 0 && *seconds <= 86400) || !(*rate > 0 && *rate <= 10000)) {
    return Fail("simulate", "--seconds must be in (0, 86400] and --rate-hz in (0, 10000]", 2);
  }
  if (!(std::abs(*latitude) <= 90)) return Fail("simulate", "--latitude-deg must be in -90..90", 2);
  sim.seed = static_cast<std::uint64_t>(*seed);
  sim.seconds = *seconds;
  sim.rate_hz = *rate;
  sim.latitude_deg = *latitude;
  sim.height_m = *height;
  sim.gravity_m_s2 = *gravity;
  sim.tilt_deg = *tilt;
  sim.device_id = args->Get("device-id").value_or(sim.device_id);

  Result<ImuGrade> grade = ParseImuGrade(args->Get("grade").value_or("mems"));
  if (!grade.ok()) return Fail("simulate", grade.status().message(), 2);
  XsensFormat format;
  const std::string delimiter = args->Get("delimiter").value_or("tab");
  if (delimiter == "tab") format.delimiter = '\t';
  else if (delimiter == "space") format.delimiter = ' ';
  else if (delimiter == "comma") format.delimiter = ',';
  else if (delimiter == "semicolon") format.delimiter = ';';
  else return Fail("simulate", "--delimiter must be tab, space, comma or semicolon", 2);
  const std::string header = args->Get("header").value_or("long");
  if (header != "long" && header != "short") return Fail("simulate", "--header must be long or short", 2);
  format.long_header = header == "long";
  const std::string names = args->Get("names").value_or("shuffled");
  if (names != "shuffled" && names != "seed") return Fail("simulate", "--names must be shuffled or seed", 2);
  const std::string prefix = args->Get("prefix").value_or("");

  std::error_code ec;
  std::filesystem::create_directories(*out, ec);
  if (ec) return Fail("simulate", *out + ": cannot create: " + ec.message());

  const ImuErrorModel imu = RandomErrorModel(*grade, sim.seed);
  const std::vector<SimulatedPose> poses = SimulateSixPosition(imu, sim);
  std::vector<int> numbers(6);
  std::iota(numbers.begin(), numbers.end(), 1);
  std::shuffle(numbers.begin(), numbers.end(), std::mt19937_64(sim.seed));
  nlohmann::json files = nlohmann::json::object();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const std::string name = prefix + (names == "seed" ? SeedName(poses[i].orientation)
                                                       : "MT_" + sim.device_id + "_00" +
                                                             std::to_string(numbers[i]) + ".txt");
    const std::string path = (std::filesystem::path(*out) / name).string();
    if (Status s = WriteFile(path, WriteXsensText(poses[i].table, format)); !s.ok()) {
      return Fail("simulate", s.message());
    }
    files[Name(poses[i].orientation)] = name;
  }
  const double g = sim.gravity_m_s2.value_or(NormalGravity(sim.latitude_deg, sim.height_m));
  const nlohmann::json truth = {
      {"grade", Name(*grade)},
      {"seed", sim.seed},
      {"seconds", sim.seconds},
      {"rate_hz", sim.rate_hz},
      {"latitude_deg", sim.latitude_deg},
      {"height_m", sim.height_m},
      {"gravity_m_s2", g},
      {"tilt_deg", sim.tilt_deg},
      {"device_id", sim.device_id},
      {"files", files},
      {"accelerometer",
       {{"bias", Vec(imu.accel_bias_m_s2)},
        {"scale_factor", Vec(imu.accel_m.diagonal())},
        {"m", Mat(imu.accel_m)},
        {"noise_density", imu.accel_noise_density},
        {"bias_walk", imu.accel_bias_walk}}},
      {"gyroscope",
       {{"bias", Vec(imu.gyro_bias_rad_s)},
        {"scale_factor", Vec(imu.gyro_m.diagonal())},
        {"m", Mat(imu.gyro_m)},
        {"noise_density", imu.gyro_noise_density},
        {"bias_walk", imu.gyro_bias_walk}}},
      {"spike_probability", imu.spike_probability},
  };
  const std::string truth_path = (std::filesystem::path(*out) / (prefix + "truth.json")).string();
  if (Status s = WriteFile(truth_path, truth.dump(2) + "\n"); !s.ok()) {
    return Fail("simulate", s.message());
  }
  std::cout << "wrote 6 recordings and " << truth_path << "\n";
  return 0;
}

}  // namespace imucal::cli
