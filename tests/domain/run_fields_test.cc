// Option fields read the same from both upload forms, with their bounds.
#include "domain/run_fields.h"

#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

Result<RunFields> Read(std::map<std::string, json> values, bool text_form) {
  return RunFields::Read(values, text_form, "six_position", SixPositionKind().fields());
}

TEST(RunFieldsTest, BothFormsReadTheSameValues) {
  Result<RunFields> text = Read({{"latitude_deg", "48.1"}, {"mode", "seed"},
                                 {"recorded_at", "2024-03-14T10:00:00+01:00"}, {"notes", "n"}}, true);
  Result<RunFields> doc = Read({{"latitude_deg", 48.1}, {"mode", "seed"},
                                {"recorded_at", "2024-03-14T10:00:00+01:00"}, {"notes", "n"}}, false);
  for (const Result<RunFields>* f : {&text, &doc}) {
    ASSERT_TRUE(f->ok()) << f->status().message();
    EXPECT_EQ((*f)->Number("latitude_deg"), 48.1);
    EXPECT_EQ((*f)->Text("mode"), "seed");
    EXPECT_EQ((*f)->Time("recorded_at"), 1710406800.0);
    EXPECT_EQ((*f)->Text("notes"), "n");
    EXPECT_EQ((*f)->Number("height_m"), std::nullopt);
  }
}

TEST(RunFieldsTest, RefusesWhatIsNotOfItsTypeOrOutOfBounds) {
  const struct {
    const char* name;
    std::map<std::string, json> values;
    bool text_form;
    StatusCode code;
    const char* detail;
  } cases[] = {
      {"not a number", {{"latitude_deg", "north"}}, true, StatusCode::kMalformed,
       "field latitude_deg: 'north' is not a number"},
      {"a string for a number", {{"latitude_deg", "48"}}, false, StatusCode::kMalformed,
       "field latitude_deg must be a number"},
      {"infinite", {{"height_m", "inf"}}, true, StatusCode::kMalformed, "is not a number"},
      {"out of bounds", {{"latitude_deg", 91}}, false, StatusCode::kInvalidInput,
       "field latitude_deg: 91 is outside -90 to 90"},
      {"below zero", {{"outlier_threshold", "-1"}}, true, StatusCode::kInvalidInput,
       "field outlier_threshold: -1 is outside 0 to 100"},
      {"no such choice", {{"gyro_unit", "rpm"}}, true, StatusCode::kMalformed,
       "field gyro_unit: 'rpm' is not one of rad/s, deg/s"},
      {"not a time", {{"recorded_at", "yesterday"}}, true, StatusCode::kMalformed,
       "field recorded_at: 'yesterday' is not an RFC 3339 time"},
      {"too long", {{"notes", std::string(5000, 'n')}}, true, StatusCode::kInvalidInput,
       "field notes is 5000 bytes long; at most 4096"},
      // A text part of a multipart form is bytes: a certificate draws UTF-8 only.
      {"not UTF-8", {{"operator", "Ana \xC3("}}, true, StatusCode::kMalformed,
       "field operator: byte 5 (0xC3) is not UTF-8; send text as UTF-8"},
      {"unknown in a form", {{"rate_hz", "100"}}, true, StatusCode::kMalformed,
       "part 'rate_hz' is neither a recording"},
      {"unknown in JSON", {{"rate_hz", 100}}, false, StatusCode::kMalformed,
       "field 'rate_hz' is not one of kind six_position (kind, recorded_at"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Result<RunFields> f = Read(c.values, c.text_form);
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(f.status().code(), c.code);
    EXPECT_NE(f.status().message().find(c.detail), std::string::npos) << f.status().message();
  }
}

// The spec's upload form (http/openapi.json, UploadForm) states every field of the
// tables with its type, bounds, choices, length and default, and no field that no
// kind takes.
TEST(RunFieldsTest, TheSpecsUploadFormStatesTheFieldTables) {
  std::ifstream file(std::string(IMUCAL_SOURCE_DIR) + "/http/openapi.json");
  const json spec = json::parse(file);
  const json& form = spec["components"]["schemas"]["UploadForm"]["properties"];
  std::set<std::string> tabled;
  const auto check = [&](const FieldSpec& f, std::string_view kind) {
    const std::string name(f.name);
    tabled.insert(name);
    ASSERT_TRUE(form.contains(name)) << kind << "'s field " << name << " is not in the spec";
    const json& p = form[name];
    // Every part of a multipart form is text: a number is a string whose pattern
    // admits a number, its bounds in words.
    EXPECT_EQ(p["type"], "string") << name;
    if (f.type == FieldSpec::Type::kNumber) {
      EXPECT_TRUE(p.contains("pattern")) << name;
      const std::string bounds =
          "a number from " + OptionNumber(f.bounds.min) + " to " + OptionNumber(f.bounds.max);
      EXPECT_EQ(p["description"].get<std::string>().rfind(bounds, 0), 0u)
          << name << ": " << p["description"] << " does not start with " << bounds;
    }
    if (f.type == FieldSpec::Type::kChoice) {
      for (std::string_view c : f.choices) {
        EXPECT_NE(std::find(p["enum"].begin(), p["enum"].end(), std::string(c)), p["enum"].end())
            << name << ": " << c;
      }
    }
    if (f.type == FieldSpec::Type::kTime) {
      EXPECT_EQ(p["format"], "date-time") << name;
    }
    if (f.type == FieldSpec::Type::kText && p.contains("maxLength")) {
      EXPECT_EQ(p["maxLength"], f.max_bytes) << name;
    }
    // A default in words: as `default`, a generated client would make the field
    // required (openapi-typescript's defaultNonNullable).
    EXPECT_FALSE(p.contains("default")) << name;
    if (!f.default_value.empty()) {
      const std::string description = p.value("description", "");
      const std::string said = "default " + f.default_value;
      EXPECT_TRUE(description.size() >= said.size() &&
                  description.compare(description.size() - said.size(), said.size(), said) == 0)
          << name << ": " << description << " does not end with " << said;
    }
  };
  for (const FieldSpec& f : CommonFields()) check(f, "every kind");
  for (const RunKind* k : RunKinds()) {
    for (const FieldSpec& f : k->fields()) check(f, k->name());
  }
  for (const auto& [name, p] : form.items()) {
    if (name == "recording") continue;  // the recordings' parts
    EXPECT_TRUE(tabled.count(name)) << "the spec's field " << name << " is no kind's";
  }
  EXPECT_EQ(form["recording"]["items"]["format"], "binary");
}

}  // namespace
}  // namespace imucal
