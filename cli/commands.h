// The imucal subcommands. Each takes argv after the subcommand name and returns
// the process exit code: 0 success, 1 bad input or failed calibration, 2 usage.
#pragma once

#include <string>

namespace imucal::cli {

// imucal run KIND ...: argv[0] is the kind (cli/run.cc).
int Run(int argc, char** argv);
int Drift(int argc, char** argv);
int Apply(int argc, char** argv);
int Simulate(int argc, char** argv);
int RateTable(int argc, char** argv);
int MultiPosition(int argc, char** argv);
int Export(int argc, char** argv);
// Runs imucal-upload, installed beside imucal, with the same arguments.
int Upload(int argc, char** argv);

}  // namespace imucal::cli
