// imucal simulate: writes recordings of an IMU with known errors (a six-position
// run, a long static recording, or a rate-table session), and the truth.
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
#include "core/number_parse.h"
#include "core/simulator.h"
#include "domain/eigen_json.h"
#include "domain/run_kind.h"

namespace imucal::cli {
namespace {

constexpr const char* kSimulateUsage =
    "usage: imucal simulate --out DIR [--kind KIND]\n"
    "                       [--seed N] [--unit U]\n"
    "                       [--seconds S] [--rate-hz R] [--grade mems|tactical]\n"
    "                       [--latitude-deg X] [--height-m H] [--gravity-m-s2 G]\n"
    "                       [--tilt-deg T] [--device-id ID]\n"
    "                       [--delimiter tab|space|comma|semicolon] [--header long|short]\n"
    "                       [--names shuffled|seed] [--prefix P]\n"
    "                       [--gyro-n N] [--gyro-b B] [--gyro-k K] [--accel-n N] [--accel-b B]\n"
    "                       [--accel-k K] [--rates-deg-s R1,R2,...] [--no-static-step]\n"
    "                       [--poses N] [--counts] [--order N] [--temperature-c T]\n"
    "six_position (default): six Xsens text exports, one per pose (--seconds each, 60), with\n"
    "  --temperature-c a Temperature column and the biases moved to that temperature;\n"
    "allan: one static recording (--seconds, default 10800) with the noise figures N (unit/sqrt(Hz)),\n"
    "  B (unit) and K (unit/sqrt(s)) in SI, the grade's where not given;\n"
    "rate_table: for +x, +y, +z up, a static step and each rate both ways (--seconds per step,\n"
    "  default 36, rounded to whole turns), and manifest.json for imucal ratetable / upload;\n"
    "multi_position: one continuous recording (--seconds, default 600) of a 50 s still start\n"
    "  and --poses poses (40), as acc.txt and gyro.txt ('t x y z'; --counts: 16-bit ADC counts);\n"
    "thermal: one still warm-up (--seconds, default 3600) from -10 towards 35 °C, the biases\n"
    "  changing as polynomials of order --order (3), the Temperature column lagging 5 s, as\n"
    "  warmup.txt;\n"
    "and truth.json, into DIR. The IMU's errors come from --unit (default: --seed), its\n"
    "noise from --seed: repeated runs of one unit keep --unit and change --seed\n"
    "(multi_position draws all of its truth from --seed)";

using json_of::Mat;
using json_of::Vec;

// The seed's listing order: z up, z down, y up, y down, x up, x down.
std::string SeedName(Orientation o) {
  const int order = 2 * (2 - o.axis) + (o.sign > 0 ? 1 : 2);
  return std::to_string(order) + "_" + static_cast<char>('x' + o.axis) +
         (o.sign > 0 ? "_up" : "_down") + ".txt";
}

// A truth's Δb(T) polynomial: {order, reference_temperature_c, coefficients [x, y, z]}.
nlohmann::json Polynomial(const ThermalModel& m) {
  return {{"order", m.order},
          {"reference_temperature_c", m.reference_temperature_c},
          {"coefficients", {m.coefficients[0], m.coefficients[1], m.coefficients[2]}}};
}

}  // namespace

int Simulate(int argc, char** argv) {
  Result<Args> args = Args::Parse(
      argc, argv, 0,
      {{"out", true}, {"seed", true}, {"unit", true}, {"seconds", true}, {"rate-hz", true}, {"grade", true},
       {"latitude-deg", true}, {"height-m", true}, {"gravity-m-s2", true}, {"tilt-deg", true},
       {"device-id", true}, {"delimiter", true}, {"header", true}, {"names", true},
       {"prefix", true}, {"kind", true}, {"gyro-n", true}, {"gyro-b", true}, {"gyro-k", true},
       {"accel-n", true}, {"accel-b", true}, {"accel-k", true}, {"rates-deg-s", true},
       {"no-static-step", false}, {"poses", true}, {"counts", false}, {"order", true},
       {"temperature-c", true}, {"help", false}});
  if (!args.ok()) return Fail("simulate", args.status().message() + "\n" + kSimulateUsage, 2);
  if (args->Has("help")) {
    std::cout << kSimulateUsage << "\n";
    return 0;
  }
  const std::optional<std::string> out = args->Get("out");
  if (!out || !args->positional().empty()) return Fail("simulate", kSimulateUsage, 2);

  // The kind of run the recordings are for, by its module (domain/kinds/).
  std::string name = args->Get("kind").value_or(std::string(SixPositionKind().name()));
  if (name == "static") {
    std::cerr << "imucal simulate: note: --kind static is now called --kind allan, as the kind "
                 "of run it is for\n";
    name = AllanKind().name();
  }
  const RunKind* kind = FindKind(name);
  if (kind == nullptr) {
    return Fail("simulate", "--kind must be one of " + KindNames(), 2);
  }
  SixPositionSimulation sim;
  const double default_seconds = kind == &AllanKind()            ? StaticSimulation{}.seconds
                                 : kind == &RateTableKind()     ? RateTableSimulation{}.seconds
                                 : kind == &MultiPositionKind() ? 600
                                 : kind == &ThermalKind()       ? ThermalSimulation{}.seconds
                                                            : sim.seconds;
  Result<double> seed = args->Number("seed", 1);
  Result<double> unit = args->Number("unit", seed.ok() ? *seed : 0);
  Result<double> seconds = args->Number("seconds", default_seconds);
  Result<double> rate = args->Number("rate-hz", sim.rate_hz);
  Result<double> latitude = args->Number("latitude-deg", sim.latitude_deg);
  Result<double> height = args->Number("height-m", sim.height_m);
  Result<std::optional<double>> gravity = args->OptionalNumber("gravity-m-s2");
  Result<double> tilt = args->Number("tilt-deg", sim.tilt_deg);
  for (const Status& s : {seed.status(), unit.status(), seconds.status(), rate.status(),
                          latitude.status(), height.status(), gravity.status(), tilt.status()}) {
    if (!s.ok()) return Fail("simulate", s.message(), 2);
  }
  for (const auto& [flag, value] : {std::pair{"--seed", *seed}, std::pair{"--unit", *unit}}) {
    if (!(value >= 0) || value != std::floor(value)) {
      return Fail("simulate", std::string(flag) + " must be a whole number >= 0", 2);
    }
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

  // The unit's errors from --unit; its noise (and the poses' headings) from --seed.
  ImuErrorModel imu = RandomErrorModel(*grade, static_cast<std::uint64_t>(*unit));
  const struct {
    const char* flag;
    double* value;
  } noise[] = {{"gyro-n", &imu.gyro_noise_density}, {"gyro-b", &imu.gyro_bias_instability},
               {"gyro-k", &imu.gyro_bias_walk},     {"accel-n", &imu.accel_noise_density},
               {"accel-b", &imu.accel_bias_instability}, {"accel-k", &imu.accel_bias_walk}};
  for (const auto& n : noise) {
    Result<double> v = args->Number(n.flag, *n.value);
    if (!v.ok()) return Fail("simulate", v.status().message(), 2);
    if (!(*v >= 0)) return Fail("simulate", std::string("--") + n.flag + " must be >= 0", 2);
    *n.value = *v;
  }
  // The unit's change of bias with temperature, from --unit as well.
  Result<double> order = args->Number("order", 3);
  Result<std::optional<double>> temperature = args->OptionalNumber("temperature-c");
  if (!order.ok() || !(*order >= 1 && *order <= 5) || *order != std::floor(*order)) {
    return Fail("simulate", "--order must be a whole number from 1 to 5", 2);
  }
  if (!temperature.ok() || (*temperature && !(**temperature >= -40 && **temperature <= 85))) {
    return Fail("simulate", "--temperature-c must be a number in -40..85", 2);
  }
  const ThermalTruth thermal =
      RandomThermalTruth(static_cast<int>(*order), static_cast<std::uint64_t>(*unit));
  sim.temperature_c = *temperature;
  sim.thermal = thermal;
  const auto write = [&](const std::string& name, const XsensTable& table) {
    return WriteFile((std::filesystem::path(*out) / (prefix + name)).string(),
                     WriteXsensText(table, format));
  };

  nlohmann::json files = nlohmann::json::object();
  std::size_t written = 0;
  if (kind == &SixPositionKind()) {
    const std::vector<SimulatedPose> poses = SimulateSixPosition(imu, sim);
    std::vector<int> numbers(6);
    std::iota(numbers.begin(), numbers.end(), 1);
    std::shuffle(numbers.begin(), numbers.end(), std::mt19937_64(sim.seed));
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const std::string name = names == "seed" ? SeedName(poses[i].orientation)
                                               : "MT_" + sim.device_id + "_00" +
                                                     std::to_string(numbers[i]) + ".txt";
      if (Status s = write(name, poses[i].table); !s.ok()) return Fail("simulate", s.message());
      files[Name(poses[i].orientation)] = prefix + name;
    }
    written = poses.size();
  } else if (kind == &AllanKind()) {
    imu.spike_probability = 0;  // the noise figures alone
    StaticSimulation st;
    st.seconds = sim.seconds;
    st.rate_hz = sim.rate_hz;
    st.latitude_deg = sim.latitude_deg;
    st.seed = sim.seed;
    st.device_id = sim.device_id;
    if (Status s = write("static.txt", SimulateStatic(imu, st)); !s.ok()) {
      return Fail("simulate", s.message());
    }
    files["static"] = prefix + "static.txt";
    written = 1;
  } else if (kind == &ThermalKind()) {
    ThermalSimulation th;
    th.seconds = sim.seconds;
    th.rate_hz = sim.rate_hz;
    th.latitude_deg = sim.latitude_deg;
    th.seed = sim.seed;
    th.device_id = sim.device_id;
    th.truth = thermal;
    if (Status s = write("warmup.txt", SimulateThermal(imu, th)); !s.ok()) return Fail("simulate", s.message());
    const nlohmann::json truth = {
        {"kind", kind->name()}, {"seed", sim.seed}, {"unit", *unit},
        {"files", {{"warmup", prefix + "warmup.txt"}}},
        {"temperature", {{"start_c", th.start_c}, {"end_c", th.end_c}, {"time_constant_s", th.time_constant_s},
                         {"sensor_lag_s", th.sensor_lag_s}, {"sensor_noise_c", th.sensor_noise_c}}},
        {"accelerometer", {{"bias_walk_m_s2_sqrt_s", imu.accel_bias_walk},
                           {"thermal", Polynomial(th.truth.accel)}}},
        {"gyroscope", {{"bias_walk_rad_s_sqrt_s", imu.gyro_bias_walk},
                       {"thermal", Polynomial(th.truth.gyro)}}}};
    const std::string truth_path = (std::filesystem::path(*out) / (prefix + "truth.json")).string();
    if (Status st = WriteFile(truth_path, truth.dump(2) + "\n"); !st.ok()) return Fail("simulate", st.message());
    std::cout << "wrote 1 recording and " << truth_path << "\n";
    return 0;
  } else if (kind == &MultiPositionKind()) {
    Result<double> poses = args->Number("poses", 40);
    if (!poses.ok() || !(*poses >= 1 && *poses <= 1000)) {
      return Fail("simulate", "--poses must be a number from 1 to 1000", 2);
    }
    MultiPositionSimulation mp;
    mp.poses = static_cast<int>(*poses);
    mp.rate_hz = sim.rate_hz;
    mp.seed = sim.seed;
    mp.counts = args->Has("counts");
    mp.gravity_m_s2 = sim.gravity_m_s2.value_or(NormalGravity(sim.latitude_deg, sim.height_m));
    // Each pose held for its share of the time after the initial period, +-20 %.
    const double hold = (sim.seconds - mp.init_static_s) / mp.poses - mp.move_s;
    if (!(hold > 1)) return Fail("simulate", "--seconds is too short for that many --poses", 2);
    mp.pose_min_s = 0.8 * hold;
    mp.pose_max_s = 1.2 * hold;
    const SimulatedMultiPosition s = SimulateMultiPosition(mp);
    for (const auto& [name, series] : {std::pair{"acc.txt", &s.accel}, std::pair{"gyro.txt", &s.gyro}}) {
      if (Status st = WriteFile((std::filesystem::path(*out) / (prefix + name)).string(),
                                WriteTriaxialText(*series));
          !st.ok()) {
        return Fail("simulate", st.message());
      }
    }
    // The truth in the model's own form: x = T K (r − b).
    const auto triad = [](const TedaldiTriad& t) {
      return nlohmann::json{{"t", Mat(t.t)}, {"k", Vec(t.scale)}, {"b", Vec(t.bias)},
                            {"angles_rad", t.misalignment}};
    };
    const nlohmann::json truth = {{"kind", kind->name()},
                                  {"seed", sim.seed},
                                  {"poses", mp.poses},
                                  {"rate_hz", mp.rate_hz},
                                  {"gravity_m_s2", mp.gravity_m_s2},
                                  {"counts", mp.counts},
                                  {"files", {{"accel", prefix + "acc.txt"}, {"gyro", prefix + "gyro.txt"}}},
                                  {"accelerometer", triad(s.accel_truth)},
                                  {"gyroscope", triad(s.gyro_truth)}};
    const std::string truth_path = (std::filesystem::path(*out) / (prefix + "truth.json")).string();
    if (Status st = WriteFile(truth_path, truth.dump(2) + "\n"); !st.ok()) {
      return Fail("simulate", st.message());
    }
    std::cout << "wrote 2 recordings and " << truth_path << "\n";
    return 0;
  } else {
    RateTableSimulation rt;
    rt.seconds = sim.seconds;
    rt.rate_hz = sim.rate_hz;
    rt.latitude_deg = sim.latitude_deg;
    rt.seed = sim.seed;
    rt.device_id = sim.device_id;
    rt.static_step = !args->Has("no-static-step");
    if (const auto rates = args->Get("rates-deg-s")) {
      rt.rates_deg_s.clear();
      for (std::string_view rest = *rates; !rest.empty();) {
        const std::size_t comma = rest.find(',');
        double r;
        if (!text::ParseDouble(rest.substr(0, comma), &r) || !(r > 0)) {
          return Fail("simulate", "--rates-deg-s: give positive rates separated by commas", 2);
        }
        rt.rates_deg_s.push_back(r);
        rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
      }
    }
    nlohmann::json manifest = nlohmann::json::array();
    for (const SimulatedRateStep& step : SimulateRateTable(imu, rt)) {
      const std::string name = "rate_" + Name(step.axis).substr(1) + "_" +
                               std::to_string(static_cast<int>(step.rate_deg_s)) + ".txt";
      if (Status s = write(name, step.table); !s.ok()) return Fail("simulate", s.message());
      manifest.push_back(
          {{"file", prefix + name}, {"axis", Name(step.axis)}, {"rate_deg_s", step.rate_deg_s}});
      ++written;
    }
    const std::string manifest_path =
        (std::filesystem::path(*out) / (prefix + "manifest.json")).string();
    if (Status s = WriteFile(manifest_path, manifest.dump(2) + "\n"); !s.ok()) {
      return Fail("simulate", s.message());
    }
    files = manifest;
  }
  const double g = sim.gravity_m_s2.value_or(NormalGravity(sim.latitude_deg, sim.height_m));
  nlohmann::json truth = {
      {"kind", kind->name()},
      {"grade", Name(*grade)},
      {"seed", sim.seed},
      {"unit", *unit},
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
        {"bias_instability", imu.accel_bias_instability},
        {"bias_walk", imu.accel_bias_walk}}},
      {"gyroscope",
       {{"bias", Vec(imu.gyro_bias_rad_s)},
        {"scale_factor", Vec(imu.gyro_m.diagonal())},
        {"m", Mat(imu.gyro_m)},
        {"noise_density", imu.gyro_noise_density},
        {"bias_instability", imu.gyro_bias_instability},
        {"bias_walk", imu.gyro_bias_walk}}},
      {"spike_probability", imu.spike_probability},
  };
  if (sim.temperature_c) {  // the biases above are at 25 °C; at temperature_c add Δb
    truth["temperature_c"] = *sim.temperature_c;
    truth["accelerometer"]["thermal"] = Polynomial(thermal.accel);
    truth["gyroscope"]["thermal"] = Polynomial(thermal.gyro);
  }
  const std::string truth_path = (std::filesystem::path(*out) / (prefix + "truth.json")).string();
  if (Status s = WriteFile(truth_path, truth.dump(2) + "\n"); !s.ok()) {
    return Fail("simulate", s.message());
  }
  std::cout << "wrote " << written << " recording" << (written == 1 ? "" : "s") << " and "
            << truth_path << "\n";
  return 0;
}

}  // namespace imucal::cli
