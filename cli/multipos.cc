// imucal multipos: imucal run multi_position with the files given as --accel and
// --gyro (one file may serve both).
#include <filesystem>
#include <iostream>
#include <string>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/run.h"

namespace imucal::cli {

int MultiPosition(int argc, char** argv) {
  const RunKind& kind = MultiPositionKind();
  const OwnFields own = {"accel_file", "gyro_file"};
  Result<Args> args =
      Args::Parse(argc, argv, 0, KindFlags(kind, {{"accel", true}, {"gyro", true}}, own));
  const std::string usage = KindUsage("multipos", kind, "--accel FILE --gyro FILE", own);
  if (!args.ok()) return Fail("multipos", args.status().message() + "\n" + usage, 2);
  if (args->Has("help")) {
    std::cout << usage << "\n";
    return 0;
  }
  const std::optional<std::string> accel = args->Get("accel"), gyro = args->Get("gyro");
  if (!accel || !gyro || !args->positional().empty()) {
    return Fail("multipos", "needs --accel FILE and --gyro FILE\n" + usage, 2);
  }
  const auto name = [](const std::string& path) {
    return std::filesystem::path(path).filename().string();
  };
  std::vector<std::string> files = {*accel};
  if (*gyro != *accel) files.push_back(*gyro);
  return RunOnFiles("multipos", kind, *args,
                    {{"accel_file", name(*accel)}, {"gyro_file", name(*gyro)}}, files);
}

}  // namespace imucal::cli
