// imucal: offline IMU calibration on the command line, over the same core as the service.
#include <malloc.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include <iostream>
#include <string>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/run.h"
#include "domain/run_kind.h"

namespace imucal::cli {

int Upload(int argc, char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string helper = (self.parent_path() / "imucal-upload").string();
  std::vector<char*> args = {const_cast<char*>(helper.c_str())};
  args.insert(args.end(), argv, argv + argc);
  args.push_back(nullptr);
  ::execv(helper.c_str(), args.data());
  return Fail("upload", helper + ": cannot run: " + std::strerror(errno));
}

}  // namespace imucal::cli

namespace {

constexpr const char* kUsage =
    "usage: imucal COMMAND [flags] ...\n"
    "  run        a run of any kind (six_position, allan, rate_table, multi_position,\n"
    "             thermal) on recordings, as the service computes an upload of them\n"
    "  calibrate  imucal run six_position: six-position calibration of six recordings\n"
    "  allan      imucal run allan: Allan deviation and noise terms of a static recording\n"
    "  ratetable  imucal run rate_table, the steps given as --step FILE:AXIS:RATE_DEG_S\n"
    "  multipos   imucal run multi_position, the files given as --accel and --gyro\n"
    "  thermal    imucal run thermal: each bias's change with temperature, from a warm-up\n"
    "  drift      run-to-run statistics over saved calibrate --json results\n"
    "  apply      correct a recording with a saved calibration\n"
    "  export     a saved calibration as PX4 or ArduPilot parameters, or Kalibr's imu.yaml\n"
    "  simulate   write simulated recordings with known errors\n"
    "  upload     send a run's recordings to an imucald service\n"
    "'imucal COMMAND --help' shows a command's flags.";

}  // namespace

int main(int argc, char** argv) {
  using namespace imucal::cli;
  // One short process that reads recording after recording: what one frees, the
  // next reuses, instead of the heap being trimmed back to the kernel and its
  // pages faulted in again (glibc's default trims at 128 KiB free).
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  if (argc < 2) {
    std::cerr << kUsage << "\n";
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "help") {
    std::cout << kUsage << "\n";
    return 0;
  }
  if (command == "run") return Run(argc - 2, argv + 2);
  if (command == "calibrate") return RunKindCommand("calibrate", imucal::SixPositionKind(), argc - 2, argv + 2);
  if (command == "allan") return RunKindCommand("allan", imucal::AllanKind(), argc - 2, argv + 2);
  if (command == "thermal") return RunKindCommand("thermal", imucal::ThermalKind(), argc - 2, argv + 2);
  if (command == "ratetable") return RateTable(argc - 2, argv + 2);
  if (command == "multipos") return MultiPosition(argc - 2, argv + 2);
  if (command == "drift") return Drift(argc - 2, argv + 2);
  if (command == "apply") return Apply(argc - 2, argv + 2);
  if (command == "export") return Export(argc - 2, argv + 2);
  if (command == "simulate") return Simulate(argc - 2, argv + 2);
  if (command == "upload") return Upload(argc - 2, argv + 2);
  std::cerr << "imucal: unknown command '" << command << "'\n" << kUsage << "\n";
  return 2;
}
