// The option fields of an upload (POST /v1/devices/{serial}/runs, POST
// /v1/calibrate), read the same way from both of its forms: the parts of a
// multipart/form-data body that have no filename, and the members of an
// application/json body. Each field has a type and, for numbers, bounds; nothing
// outside them reaches a kind. The command line's `imucal run KIND` reads its
// flags as the same fields (FlagOf), so a value gets the same verdict and the same
// words from both.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/option_bounds.h"
#include "core/status.h"

namespace imucal {

// One option field of a kind: its name, type and bounds (the bounds are core's,
// which its options' Check() holds them to), and what a user reads about it.
struct FieldSpec {
  enum class Type { kNumber, kText, kChoice, kTime };
  std::string_view name;
  Type type = Type::kText;
  Bounds bounds = {};                          // kNumber: checked by CheckBounds
  std::vector<std::string_view> choices = {};  // kChoice: the value must be one of these
  std::size_t max_bytes = 256;                 // kText
  std::string_view unit = {};                  // kNumber: "deg", "m", "m/s2", ...
  std::string default_value = {};              // as a form spells it; empty: none, or see help
  std::string_view help = {};                  // one line
};

// The command-line flag of a field: "--height-m" for height_m.
std::string FlagOf(std::string_view field_name);

// The fields every kind takes: kind, recorded_at (RFC 3339), operator, rig, notes.
const std::vector<FieldSpec>& CommonFields();

class RunFields {
 public:
  // Reads `values` (by field name: JSON strings from a multipart body, where
  // `text_form` is set and numbers are parsed from text; any JSON from a JSON
  // body) against the common fields and `kind_fields`. Errors name the field:
  // kMalformed for an unknown field, a number or time that is not one, a choice
  // not among its choices; kInvalidInput for a number out of bounds. `kind` names
  // the kind in messages.
  static Result<RunFields> Read(const std::map<std::string, nlohmann::json>& values,
                                bool text_form, std::string_view kind,
                                const std::vector<FieldSpec>& kind_fields);

  // A field's value, nullopt when it was not given (kNumber, kText or kChoice, kTime).
  std::optional<double> Number(std::string_view name) const;
  std::optional<std::string> Text(std::string_view name) const;
  std::optional<double> Time(std::string_view name) const;  // seconds since 1970, UTC

 private:
  std::map<std::string, nlohmann::json, std::less<>> values_;  // numbers and strings
  std::map<std::string, double, std::less<>> times_;
};

}  // namespace imucal
