// The option fields of an upload (POST /v1/devices/{serial}/runs, POST
// /v1/calibrate), read the same way from both of its forms: the parts of a
// multipart/form-data body that have no filename, and the members of an
// application/json body. Each field has a type and, for numbers, bounds; nothing
// outside them reaches a kind.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/status.h"

namespace imucal {

struct FieldSpec {
  enum class Type { kNumber, kText, kChoice, kTime };
  std::string_view name;
  Type type = Type::kText;
  double min = 0, max = 0;                // kNumber: the value must lie in [min, max]
  std::vector<std::string_view> choices = {};  // kChoice: the value must be one of these
  std::size_t max_bytes = 256;            // kText
};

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
