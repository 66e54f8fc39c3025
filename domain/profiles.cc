#include "domain/profiles.h"

#include <vector>

#include "core/messages.h"
#include "domain/noise_json.h"
#include "domain/rfc3339.h"

namespace imucal {
namespace {

using nlohmann::json;

struct Member {
  std::string_view path;  // dotted
  enum class Type { kText, kInteger, kNumber, kRule } type;
  double min = 0, max = 0;  // kText: bytes; kInteger, kNumber: the bounds (a tolerance > 0)
  bool device_only = false;
};

const std::vector<Member>& Members() {
  using T = Member::Type;
  static const std::vector<Member> members = {
      {"model", T::kText, 1, 64, true},
      {"owner", T::kText, 0, 200},
      {"notes", T::kText, 0, 2000},
      {"calibration_interval_days", T::kInteger, 1, 3650},
      {"decision_rule", T::kRule},
      {"tolerances.accelerometer.bias_m_s2", T::kNumber, 0, 10},
      {"tolerances.accelerometer.scale_factor", T::kNumber, 0, 1},
      {"tolerances.accelerometer.misalignment_rad", T::kNumber, 0, 0.5},
      {"tolerances.gyroscope.bias_rad_s", T::kNumber, 0, 1},
      {"tolerances.gyroscope.scale_factor", T::kNumber, 0, 1},
      {"tolerances.gyroscope.misalignment_rad", T::kNumber, 0, 0.5},
      {"tolerances.accelerometer.random_walk", T::kNumber, 0, 1},
      {"tolerances.accelerometer.bias_instability", T::kNumber, 0, 1},
      {"tolerances.accelerometer.rate_random_walk", T::kNumber, 0, 1},
      {"tolerances.gyroscope.random_walk", T::kNumber, 0, 1},
      {"tolerances.gyroscope.bias_instability", T::kNumber, 0, 1},
      {"tolerances.gyroscope.rate_random_walk", T::kNumber, 0, 1},
      {"temperature_coefficients.accelerometer_bias_m_s2_per_c", T::kNumber, 0, 1},
      {"temperature_coefficients.gyroscope_bias_rad_s_per_c", T::kNumber, 0, 0.1},
  };
  return members;
}

json::json_pointer Pointer(std::string_view dotted) {
  std::string p(1, '/');
  for (char c : dotted) p += c == '.' ? '/' : c;
  return json::json_pointer(p);
}

Status CheckMember(const Member& m, const json& v, bool device) {
  const std::string field = "profile field " + std::string(m.path);
  if (m.device_only && !device) {
    return Status::Malformed(field + " belongs to a device's profile, not a model's");
  }
  switch (m.type) {
    case Member::Type::kText:
      if (!v.is_string()) return Status::Malformed(field + " must be a string");
      if (v.get_ref<const std::string&>().size() < m.min ||
          v.get_ref<const std::string&>().size() > m.max) {
        return Status::InvalidInput(field + text::Format(" must have %g to %g bytes", m.min, m.max));
      }
      return Status::Ok();
    case Member::Type::kRule:
      if (!v.is_string() || !ParseDecisionRule(v.get<std::string>())) {
        return Status::Malformed(field + " must be \"simple\" or \"guarded\"");
      }
      return Status::Ok();
    case Member::Type::kInteger:
      if (!v.is_number_integer()) return Status::Malformed(field + " must be a whole number");
      if (v.get<double>() < m.min || v.get<double>() > m.max) {
        return Status::InvalidInput(field + text::Format(" must be within %g..%g", m.min, m.max));
      }
      return Status::Ok();
    case Member::Type::kNumber:
      if (!v.is_number()) return Status::Malformed(field + " must be a number");
      if (!(v.get<double>() > m.min && v.get<double>() <= m.max)) {
        return Status::InvalidInput(field + text::Format(" must be above %g and at most %g", m.min, m.max));
      }
      return Status::Ok();
  }
  return Status::Ok();
}

// Every leaf of `node` must be a known member; objects between. `at`: the JSON
// Pointer of `node` in the document sent.
Status CheckNode(const json& node, const std::string& prefix, const std::string& at, bool device,
                 json* out) {
  for (const auto& [key, value] : node.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const std::string pointer = at + PointerToken(key);
    const Member* member = nullptr;
    bool is_parent = false;
    for (const Member& m : Members()) {
      if (m.path == path) member = &m;
      if (m.path.substr(0, path.size() + 1) == path + ".") is_parent = true;
    }
    if (member != nullptr) {
      if (Status s = CheckMember(*member, value, device); !s.ok()) {
        return std::move(s).At(pointer);
      }
      (*out)[Pointer(path)] = value;
    } else if (is_parent) {
      if (!value.is_object()) {
        return Status::Malformed("profile field " + path + " must be an object").At(pointer);
      }
      if (Status s = CheckNode(value, path, pointer, device, out); !s.ok()) return s;
    } else {
      std::string known;
      for (const Member& m : Members()) {
        if (!m.device_only || device) known += (known.empty() ? "" : ", ") + std::string(m.path);
      }
      return Status::Malformed("profile field " + path + " is not known; the fields are " + known)
          .At(pointer);
    }
  }
  return Status::Ok();
}

std::optional<double> Number(const json& doc, std::string_view path) {
  const json::json_pointer p = Pointer(path);
  return doc.contains(p) ? std::optional<double>(doc[p].get<double>()) : std::nullopt;
}

std::string Text(const json& doc, std::string_view path) {
  const json::json_pointer p = Pointer(path);
  return doc.contains(p) ? doc[p].get<std::string>() : std::string();
}

Profile FromDocument(const json& doc) {
  Profile p;
  if (doc.contains("model")) p.model = doc["model"].get<std::string>();
  p.owner = Text(doc, "owner");
  p.notes = Text(doc, "notes");
  if (doc.contains("calibration_interval_days")) {
    p.calibration_interval_days = doc["calibration_interval_days"].get<int>();
  }
  if (doc.contains("decision_rule")) {
    p.decision_rule = ParseDecisionRule(doc["decision_rule"].get<std::string>()).value_or(DecisionRule::kSimple);
  }
  Tolerances& t = p.tolerances;
  t.accel_bias_m_s2 = Number(doc, "tolerances.accelerometer.bias_m_s2");
  t.accel_scale_factor = Number(doc, "tolerances.accelerometer.scale_factor");
  t.accel_misalignment_rad = Number(doc, "tolerances.accelerometer.misalignment_rad");
  t.gyro_bias_rad_s = Number(doc, "tolerances.gyroscope.bias_rad_s");
  t.gyro_scale_factor = Number(doc, "tolerances.gyroscope.scale_factor");
  t.gyro_misalignment_rad = Number(doc, "tolerances.gyroscope.misalignment_rad");
  for (int term = 0; term < 3; ++term) {
    const std::string name = kNoiseTermNames[term];
    t.accel_noise[term] = Number(doc, "tolerances.accelerometer." + name);
    t.gyro_noise[term] = Number(doc, "tolerances.gyroscope." + name);
  }
  p.accel_bias_tempco_m_s2_per_c = Number(doc, "temperature_coefficients.accelerometer_bias_m_s2_per_c");
  p.gyro_bias_tempco_rad_s_per_c = Number(doc, "temperature_coefficients.gyroscope_bias_rad_s_per_c");
  return p;
}

// The newest version of `subject`, or nullopt.
Result<std::optional<ProfileVersion>> Newest(Store& store, const std::string& subject) {
  Result<std::vector<ProfileVersion>> versions = store.ProfileVersions(subject);
  if (!versions.ok()) return versions.status();
  if (versions->empty()) return std::optional<ProfileVersion>();
  return std::optional<ProfileVersion>(std::move(versions->front()));
}

json Source(const std::optional<ProfileVersion>& v) {
  if (!v) return nullptr;
  return {{"subject", v->subject}, {"version", v->version}};
}

}  // namespace

Result<json> ReadProfileDocument(std::string_view body, bool device) {
  json doc;
  try {
    doc = json::parse(body);
  } catch (const json::parse_error& e) {
    // e.byte counts from 1 at the byte where parsing stopped.
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < body.size(); ++i) {
      if (body[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    return Status::Malformed("the profile is not valid JSON: line " + std::to_string(line) +
                             ", column " + std::to_string(column));
  }
  if (!doc.is_object()) return Status::Malformed("the profile must be a JSON object");
  json out = json::object();
  if (Status s = CheckNode(doc, "", "", device, &out); !s.ok()) return s;
  return out;
}

std::string ProductCodeOf(const json& document) {
  const auto it = document.is_object() ? document.find("product_code") : document.end();
  return it != document.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::string ModelSubject(const std::string& product_code) { return "model:" + product_code; }
std::string DeviceSubject(const std::string& serial) { return "device:" + serial; }

Result<std::optional<EffectiveProfile>> DeviceProfile(Store& store, const std::string& serial,
                                                      const std::string& product_code) {
  Result<std::optional<ProfileVersion>> own = Newest(store, DeviceSubject(serial));
  if (!own.ok()) return own.status();
  const json own_doc = *own ? json::parse((*own)->document_json, nullptr, false) : json::object();
  const std::string model = own_doc.contains("model") ? own_doc["model"].get<std::string>() : product_code;
  std::optional<ProfileVersion> inherited;
  if (!model.empty()) {
    Result<std::optional<ProfileVersion>> m = Newest(store, ModelSubject(model));
    if (!m.ok()) return m.status();
    inherited = std::move(m.value());
  }
  if (!*own && !inherited) return std::optional<EffectiveProfile>();
  json merged = inherited ? json::parse(inherited->document_json, nullptr, false) : json::object();
  merged.merge_patch(own_doc);
  if (!model.empty()) merged["model"] = model;
  EffectiveProfile e{FromDocument(merged), merged,
                     {{"model", Source(inherited)}, {"device", Source(*own)}}};
  return std::optional<EffectiveProfile>(std::move(e));
}

json ProfileHistoryJson(const std::string& subject, const std::vector<ProfileVersion>& versions) {
  json list = json::array();
  for (const ProfileVersion& v : versions) {
    list.push_back({{"version", v.version},
                    {"profile", json::parse(v.document_json, nullptr, false)},
                    {"actor", v.actor},
                    {"created_at", FormatRfc3339(v.created_at_unix_s, 3)}});
  }
  return {{"subject", subject},
          {"current", list.empty() ? json(nullptr) : list.front()},
          {"versions", list}};
}

}  // namespace imucal
