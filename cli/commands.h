// The imucal subcommands. Each takes argv after the subcommand name and returns
// the process exit code: 0 success, 1 bad input or failed calibration, 2 usage.
#pragma once

#include <string>

namespace imucal::cli {

int Calibrate(int argc, char** argv);
int Drift(int argc, char** argv);
int Apply(int argc, char** argv);
int Simulate(int argc, char** argv);

// Prints `message` to stderr as "imucal <command>: message" and returns `code`.
int Fail(const char* command, const std::string& message, int code = 1);

}  // namespace imucal::cli
