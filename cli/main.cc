// imucal: offline IMU calibration on the command line, over the same core as the service.
#include <cstring>
#include <iostream>
#include <string>

#include "cli/commands.h"

namespace imucal::cli {

int Fail(const char* command, const std::string& message, int code) {
  std::cerr << "imucal " << command << ": " << message << "\n";
  return code;
}

}  // namespace imucal::cli

namespace {

constexpr const char* kUsage =
    "usage: imucal COMMAND [flags] ...\n"
    "  calibrate  six-position calibration of six recordings (Xsens text or CSV)\n"
    "  drift      run-to-run statistics over saved calibrate --json results\n"
    "  apply      correct a recording with a saved calibration\n"
    "  simulate   write a simulated six-position run with known errors\n"
    "'imucal COMMAND --help' shows a command's flags.";

}  // namespace

int main(int argc, char** argv) {
  using namespace imucal::cli;
  if (argc < 2) {
    std::cerr << kUsage << "\n";
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "help") {
    std::cout << kUsage << "\n";
    return 0;
  }
  if (command == "calibrate") return Calibrate(argc - 2, argv + 2);
  if (command == "drift") return Drift(argc - 2, argv + 2);
  if (command == "apply") return Apply(argc - 2, argv + 2);
  if (command == "simulate") return Simulate(argc - 2, argv + 2);
  std::cerr << "imucal: unknown command '" << command << "'\n" << kUsage << "\n";
  return 2;
}
