// Reading and bounding the option fields of an upload.
#include "domain/run_fields.h"

#include <algorithm>
#include <cmath>

#include "core/messages.h"
#include "core/number_parse.h"
#include "domain/rfc3339.h"
#include "domain/utf8.h"

namespace imucal {
namespace {

using nlohmann::json;
using Type = FieldSpec::Type;

std::string Names(const std::vector<const FieldSpec*>& specs) {
  std::string list;
  for (const FieldSpec* f : specs) list += (list.empty() ? "" : ", ") + std::string(f->name);
  return list;
}

}  // namespace

std::string FlagOf(std::string_view field_name) {
  std::string flag = "--" + std::string(field_name);
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

const std::vector<FieldSpec>& CommonFields() {
  static const std::vector<FieldSpec> fields = {
      {.name = "kind", .type = Type::kText, .max_bytes = 64, .help = "the kind of run"},
      {.name = "recorded_at", .type = Type::kTime,
       .help = "when the test was made, RFC 3339 (default: the upload's time)"},
      {.name = "operator", .type = Type::kText, .max_bytes = 256, .help = "who made the test"},
      {.name = "rig", .type = Type::kText, .max_bytes = 256, .help = "the fixture or table used"},
      {.name = "notes", .type = Type::kText, .max_bytes = 4096, .help = "free text kept with the run"},
  };
  return fields;
}

Result<RunFields> RunFields::Read(const std::map<std::string, json>& values, bool text_form,
                                  std::string_view kind, const std::vector<FieldSpec>& kind_fields) {
  std::vector<const FieldSpec*> specs;
  for (const FieldSpec& f : CommonFields()) specs.push_back(&f);
  for (const FieldSpec& f : kind_fields) specs.push_back(&f);
  RunFields out;
  for (const auto& [field_name, value] : values) {
    const std::string& name = field_name;  // a structured binding cannot be captured in C++17
    const auto spec = std::find_if(specs.begin(), specs.end(),
                                   [&](const FieldSpec* f) { return f->name == name; });
    if (spec == specs.end()) {
      return Status::Malformed(
          (text_form ? "part " + text::Quote(name) +
                           " is neither a recording (a part with a filename, as curl -F "
                           "'name=@file.txt' sends) nor a field of kind "
                     : "field " + text::Quote(name) + " is not one of kind ") +
          std::string(kind) + " (" + Names(specs) + ")")
          .At(PointerToken(name));
    }
    const FieldSpec& f = **spec;
    const std::string where = "field " + std::string(f.name);
    const std::string pointer = PointerToken(f.name);
    if (value.is_null()) continue;
    if (f.type == Type::kNumber) {
      double v = 0;
      if (text_form) {
        const std::string& s = value.get_ref<const std::string&>();
        if (!text::ParseDouble(text::Trim(s), &v) || !std::isfinite(v)) {
          return Status::Malformed(where + ": " + text::Quote(s) + " is not a number").At(pointer);
        }
      } else if (!value.is_number()) {
        return Status::Malformed(where + " must be a number").At(pointer);
      } else {
        v = value.get<double>();
      }
      if (Status s = CheckBounds(f.name, v, f.bounds); !s.ok()) return s;
      out.values_[std::string(f.name)] = v;
      continue;
    }
    if (!value.is_string()) return Status::Malformed(where + " must be a string").At(pointer);
    const std::string& s = value.get_ref<const std::string&>();
    if (const std::optional<std::size_t> bad = utf8::FirstInvalid(s)) {
      return Status::Malformed(where + ": byte " + std::to_string(*bad + 1) + " (" +
                               text::ByteHex(static_cast<unsigned char>(s[*bad])) +
                               ") is not UTF-8; send text as UTF-8")
          .At(pointer);
    }
    if (f.type == Type::kChoice) {
      if (std::find(f.choices.begin(), f.choices.end(), s) == f.choices.end()) {
        std::string list;
        for (std::string_view c : f.choices) list += (list.empty() ? "" : ", ") + std::string(c);
        return Status::Malformed(where + ": " + text::Quote(s) + " is not one of " + list)
            .At(pointer);
      }
    } else if (f.type == Type::kTime) {
      Result<double> t = ParseRfc3339(s);
      if (!t.ok()) return Status::Malformed(where + ": " + t.status().message()).At(pointer);
      out.times_[std::string(f.name)] = *t;
    } else if (s.size() > f.max_bytes) {
      return Status::InvalidInput(where + " is " + std::to_string(s.size()) +
                                  " bytes long; at most " + std::to_string(f.max_bytes) +
                                  " are accepted")
          .At(pointer);
    }
    out.values_[std::string(f.name)] = s;
  }
  return out;
}

std::optional<double> RunFields::Number(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || !it->second.is_number()) return std::nullopt;
  return it->second.get<double>();
}

std::optional<std::string> RunFields::Text(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || !it->second.is_string()) return std::nullopt;
  return it->second.get<std::string>();
}

std::optional<double> RunFields::Time(std::string_view name) const {
  const auto it = times_.find(name);
  if (it == times_.end()) return std::nullopt;
  return it->second;
}

}  // namespace imucal
