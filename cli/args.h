// Command-line flags of the imucal commands (--flag VALUE, --flag=VALUE, --switch)
// and their error reporting.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "core/units.h"

namespace imucal::cli {

struct FlagSpec {
  std::string name;  // without the leading "--"
  bool takes_value;
};

class Args {
 public:
  // Parses argv[first..argc); flags not in `flags` are errors.
  static Result<Args> Parse(int argc, char** argv, int first, const std::vector<FlagSpec>& flags);

  bool Has(std::string_view name) const { return values_.count(std::string(name)) > 0; }
  // The flag's value; the last one when it was given more than once.
  std::optional<std::string> Get(std::string_view name) const;
  // Every value of a flag that may be repeated (--step A --step B), in order.
  std::vector<std::string> All(std::string_view name) const;
  // The flag's value as a finite number, `fallback` when absent.
  Result<double> Number(std::string_view name, double fallback) const;
  Result<std::optional<double>> OptionalNumber(std::string_view name) const;
  // --accel-unit m/s2|g and --gyro-unit rad/s|deg/s, defaults where absent.
  Result<InputUnits> Units() const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positional_;
};

// Prints `message` to stderr as "imucal <command>: message" and returns `code`
// (1 for bad input or a failed calibration, 2 for a usage error).
int Fail(const char* command, const std::string& message, int code = 1);

}  // namespace imucal::cli
