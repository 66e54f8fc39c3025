// Flag parsing.
#include "cli/args.h"

#include <iostream>

#include "core/messages.h"
#include "core/number_parse.h"

namespace imucal::cli {

int Fail(const char* command, const std::string& message, int code) {
  std::cerr << "imucal " << command << ": " << message << "\n";
  return code;
}

Result<Args> Args::Parse(int argc, char** argv, int first, const std::vector<FlagSpec>& flags) {
  Args args;
  for (int i = first; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.substr(0, 2) != "--" || arg == "--") {
      args.positional_.emplace_back(arg);
      continue;
    }
    const std::size_t eq = arg.find('=');
    const std::string_view name = arg.substr(2, eq == std::string_view::npos ? arg.npos : eq - 2);
    const FlagSpec* spec = nullptr;
    for (const FlagSpec& f : flags) {
      if (f.name == name) spec = &f;
    }
    if (spec == nullptr) return Status::InvalidInput("unknown flag --" + std::string(name));
    std::string value;
    if (spec->takes_value) {
      if (eq != std::string_view::npos) {
        value = arg.substr(eq + 1);
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        return Status::InvalidInput("flag --" + std::string(name) + " needs a value");
      }
    } else if (eq != std::string_view::npos) {
      return Status::InvalidInput("flag --" + std::string(name) + " takes no value");
    }
    args.values_[std::string(name)].push_back(value);
  }
  return args;
}

std::optional<std::string> Args::Get(std::string_view name) const {
  auto it = values_.find(std::string(name));
  if (it == values_.end()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> Args::All(std::string_view name) const {
  auto it = values_.find(std::string(name));
  return it == values_.end() ? std::vector<std::string>() : it->second;
}

Result<std::optional<double>> Args::OptionalNumber(std::string_view name) const {
  const std::optional<std::string> v = Get(name);
  if (!v) return std::optional<double>();
  double x;
  if (!text::ParseDouble(*v, &x)) {
    return Status::InvalidInput("flag --" + std::string(name) + ": " + text::Quote(*v) +
                                " is not a number");
  }
  return std::optional<double>(x);
}

Result<double> Args::Number(std::string_view name, double fallback) const {
  Result<std::optional<double>> v = OptionalNumber(name);
  if (!v.ok()) return v.status();
  return v->value_or(fallback);
}

Result<InputUnits> Args::Units() const {
  InputUnits units;
  if (const auto name = Get("accel-unit")) {
    Result<AccelUnit> a = ParseAccelUnit(*name);
    if (!a.ok()) return a.status();
    units.accel = *a;
  }
  if (const auto name = Get("gyro-unit")) {
    Result<GyroUnit> g = ParseGyroUnit(*name);
    if (!g.ok()) return g.status();
    units.gyro = *g;
  }
  return units;
}

}  // namespace imucal::cli
