// Seed mode against the seed's own script: the pandas port of the report's
// Appendix C (bench/seed_appendix_c.py) and `imucal calibrate --mode seed` on the
// same raw files must agree, outlier removal included.
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/file_helpers.h"

namespace imucal {
namespace {

using imucal::testing::Slurp;

namespace fs = std::filesystem;

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SeedScriptTest, SeedModeAgreesWithThePandasScriptOnRawFiles) {
  const fs::path dir = fs::temp_directory_path() / ("imucal_seed_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "runs");
  // Two runs in the seed's layout: space-delimited, 12-line header, names whose
  // sorted order is the seed's pose order.
  for (int r = 1; r <= 2; ++r) {
    ASSERT_EQ(Shell(std::string(IMUCAL_CLI) + " simulate --out " + (dir / "runs").string() +
                  " --seed " + std::to_string(r) + " --seconds 20 --delimiter space --names seed" +
                  " --prefix run" + std::to_string(r) + "_ >/dev/null"),
              0);
    fs::rename(dir / "runs" / ("run" + std::to_string(r) + "_truth.json"),
               dir / ("truth" + std::to_string(r) + ".json"));
  }
  ASSERT_EQ(Shell("/usr/bin/python3 " + std::string(IMUCAL_SOURCE_DIR) +
                "/bench/seed_appendix_c.py " + (dir / "runs").string() + " 2 " +
                (dir / "script.json").string() + " >/dev/null"),
            0);
  const nlohmann::json script = nlohmann::json::parse(Slurp(dir / "script.json"));
  ASSERT_EQ(script.size(), 2u);
  for (int r = 1; r <= 2; ++r) {
    SCOPED_TRACE("run " + std::to_string(r));
    const fs::path out = dir / ("imucal" + std::to_string(r) + ".json");
    ASSERT_EQ(Shell(std::string(IMUCAL_CLI) + " calibrate --mode seed --json " +
                  (dir / "runs").string() + "/run" + std::to_string(r) + "_*.txt > " +
                  out.string()),
              0);
    const nlohmann::json ours = nlohmann::json::parse(Slurp(out));
    const nlohmann::json& theirs = script[r - 1];
    for (const char* sensor : {"accelerometer", "gyroscope"}) {
      for (const char* field : {"bias", "scale_factor"}) {
        for (int k = 0; k < 3; ++k) {
          const double a = ours[sensor][field][k].get<double>();
          const double b = theirs[sensor][field][k].get<double>();
          // Same data, same filter, same formulas: only summation order differs
          // (numpy sums pairwise).
          EXPECT_NEAR(a, b, 1e-12 * std::max(1.0, std::abs(b)))
              << sensor << "." << field << "[" << k << "]";
        }
      }
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imucal
