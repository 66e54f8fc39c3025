#include "domain/certificate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/messages.h"
#include "domain/rfc3339.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

constexpr const char* kAxes = "xyz";
constexpr const char* kNotStated = "not stated";

std::string TextOr(const json& v, const std::string& otherwise) {
  return v.is_string() && !v.get_ref<const std::string&>().empty() ? v.get<std::string>() : otherwise;
}

// The parameters a run reports, in the order the certificate lists them: name,
// unit, and where each sits in a block of the run's JSON.
struct Parameter {
  std::string name, unit;
  std::string sensor, field;  // "accelerometer", "bias"
  int row = 0, col = -1;      // col >= 0: a matrix entry
};

// A six-position run's accelerometer and gyroscope, or a rate table's gyroscope
// with its misalignment.
std::vector<Parameter> Parameters(bool rate_table) {
  std::vector<Parameter> list;
  const auto per_axis = [&](const char* label, const char* unit, const char* sensor,
                            const char* field) {
    for (int i = 0; i < 3; ++i) list.push_back({std::string(label) + " " + kAxes[i], unit, sensor, field, i});
  };
  const auto off_diagonal = [&](const char* label, const char* sensor) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i != j) {
          list.push_back({std::string(label) + " " + kAxes[i] + kAxes[j], "rad", sensor,
                          "misalignment", i, j});
        }
      }
    }
  };
  if (!rate_table) {
    per_axis("accelerometer bias", "m/s2", "accelerometer", "bias");
    per_axis("accelerometer scale factor", "1", "accelerometer", "scale_factor");
    off_diagonal("accelerometer misalignment", "accelerometer");
  }
  per_axis("gyroscope bias", "rad/s", "gyroscope", "bias");
  per_axis("gyroscope scale factor", "1", "gyroscope", "scale_factor");
  if (rate_table) off_diagonal("gyroscope misalignment", "gyroscope");
  return list;
}

// obj[key], or null when obj is not an object or has no such member.
const json& Get(const json& obj, const char* key) {
  static const json kNull = nullptr;
  if (!obj.is_object()) return kNull;
  const auto it = obj.find(key);
  return it == obj.end() ? kNull : *it;
}

// The parameter's value in `block` ({accelerometer {...}, gyroscope {...}}), or null.
const json& ValueIn(const json& block, const Parameter& p) {
  static const json kNull = nullptr;
  const json& v = Get(Get(block, p.sensor.c_str()), p.field.c_str());
  if (!v.is_array() || v.size() != 3) return kNull;
  const json& r = v[p.row];
  if (p.col < 0) return r;
  return r.is_array() && r.size() == 3 ? r[p.col] : kNull;
}

// v printed, to U's decimals when `u` is a number; `otherwise` when v is none.
std::string Printed(const json& v, const char* otherwise, const json& u = nullptr) {
  if (!v.is_number()) return otherwise;
  return CertificateValue(v.get<double>(),
                          u.is_number() ? std::optional<double>(u.get<double>()) : std::nullopt);
}

// The conformity entry of the parameter in a block, or null.
const json& Judged(const json& block, const Parameter& p) {
  static const json kNull = nullptr;
  std::string id = p.sensor + "." + p.field + "." + kAxes[p.row];
  if (p.col >= 0) id += kAxes[p.col];
  const json& list = Get(Get(block, "conformity"), "parameters");
  if (!list.is_array()) return kNull;
  for (const json& e : list) {
    if (Get(e, "parameter") == id) return e;
  }
  return kNull;
}

std::string VerdictText(const json& block) {
  return TextOr(Get(Get(block, "conformity"), "verdict"), "not judged");
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string CertificateNumber(std::int64_t number) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "IMUCAL-%06lld", static_cast<long long>(number));
  return buffer;
}

std::string CertificateValue(double value, std::optional<double> expanded_uncertainty) {
  if (!expanded_uncertainty || !(*expanded_uncertainty > 0) || !std::isfinite(*expanded_uncertainty)) {
    return text::Format("%.6g", value);
  }
  const int decimals =
      std::clamp(1 - static_cast<int>(std::floor(std::log10(*expanded_uncertainty))), 0, 15);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string s = buffer;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // no "-0.000"
  return s;
}

Result<CertificateContent> BuildCertificate(const StoredRun& run, const std::string& released_by) {
  const std::string which = "run " + std::to_string(run.run_id) + " of " + run.device;
  if (!run.certificate) {
    return Status::Conflict(which + " has not been released: a certificate is issued for a "
                            "released run (POST .../release, admin)");
  }
  const json doc = json::parse(run.calibration_json, nullptr, false);
  const RunKind* kind = FindKind(run.kind);
  const bool rate_table = kind == &RateTableKind();
  if (kind == nullptr || !kind->certified() || !doc.is_object()) {
    return Status::InvalidInput(which + " is a " + run.kind +
                                " run: certificates cover " + CertifiedKindNames() + " runs");
  }
  if (!Get(doc, "uncertainty").is_object()) {
    return Status::InvalidInput(which + " has no uncertainty budget (" +
                                TextOr(Get(doc, "uncertainty_note"), "seed mode") +
                                "): no certificate can state its results");
  }
  const json& u = Get(doc, "uncertainty");
  const json& found = Get(doc, "as_found");
  const json& left = Get(doc, "as_left");
  const json profile = Get(doc, "profile");
  const json& profile_doc = Get(profile, "document");

  CertificateContent c;
  c.number = CertificateNumber(run.certificate->number);
  c.title = "Calibration certificate";
  if (!run.accepted) {
    // A record is never changed, only withdrawn: what it stated stays legible.
    c.title += " - WITHDRAWN";
    c.sections.push_back(
        {"Withdrawn",
         {{"Reason", run.reject_reason.value_or("none given")}},
         {},
         {},
         {"This certificate is withdrawn: its run was rejected after it was released. The "
          "results below must not be used."}});
  }

  std::string device_id = TextOr(Get(doc, "device_id"), "not in the recordings");
  for (const json& p : Get(doc, "positions")) {
    device_id = TextOr(Get(p, "device_id"), device_id);
  }
  c.sections.push_back({"Item calibrated",
                        {{"Serial number", run.device},
                         {"DeviceId", device_id},
                         {"Product code", TextOr(Get(doc, "product_code"), "not in the recordings")},
                         {"Owner", TextOr(Get(profile_doc, "owner"), kNotStated)}},
                        {}, {}, {}});
  c.sections.push_back(
      {"Calibration",
       {{"Certificate number", c.number},
        {"Method", rate_table ? "rate table, both directions about each axis; 12-parameter "
                                "least squares w = (I + M) (table rate + Earth rate) + b "
                                "(imucal, full model)"
                              : "six-position static test; 12-parameter least squares "
                                "u = (I + M) a + b (imucal, standard mode)"},
        {"Run", std::to_string(run.run_id)},
        {"Date of calibration", FormatRfc3339(run.recorded_at_unix_s)},
        {"Date of issue", FormatRfc3339(run.certificate->issued_at_unix_s)},
        {"Operator", run.operator_name.empty() ? kNotStated : run.operator_name},
        {"Released by", released_by},
        {"Reference equipment (rig)", run.rig.empty() ? kNotStated : run.rig},
        {"Inputs (SHA-256)", run.content_sha256}},
       {}, {}, {}});
  const json& t = Get(doc, "temperature_c");
  CertificateSection conditions{
      "Conditions",
      {{"Temperature", t.is_number() ? text::Format("%.1f degC (mean of the poses)", t.get<double>())
                                     : "not recorded"},
       {"Latitude", Printed(Get(doc, "latitude_deg"), "?") + " deg (" +
                        TextOr(Get(doc, "latitude_source"), "given") + ")"}},
      {}, {}, {}};
  if (rate_table) {
    conditions.fields.push_back({"Earth rate along the table axis",
                                 Printed(Get(doc, "earth_rate_up_rad_s"), "?") + " rad/s"});
  } else {
    conditions.fields.push_back(
        {"Local gravity", Printed(Get(doc, "gravity_m_s2"), "?") + " m/s2, " +
                              (Get(doc, "gravity_source") == "given" ? "measured (given with the run)"
                                                                     : "WGS-84 normal gravity")});
    conditions.fields.push_back({"Height", Printed(Get(doc, "height_m"), "?") + " m"});
  }
  c.sections.push_back(conditions);

  CertificateSection results{"Results", {}, {"Parameter", "Value", "U (k = 2)", "Unit"}, {}, {}};
  const json calibrated = {{"accelerometer", Get(doc, "accelerometer")},
                           {"gyroscope", Get(doc, "gyroscope")}};
  const std::vector<Parameter> parameters = Parameters(rate_table);
  for (const Parameter& p : parameters) {
    const json& U = ValueIn(Get(u, "expanded"), p);
    results.rows.push_back({p.name, Printed(ValueIn(calibrated, p), "not observable", U),
                            Printed(U, "-", U), p.unit});
  }
  results.paragraphs.push_back(
      rate_table ? "Correction to apply to the gyroscope: x = C (raw - b), C = (I + M)^-1, with "
                   "the values above."
                 : "Correction to apply: x = C (raw - b), C = (I + M)^-1, with the values above; "
                   "the gyroscope scale factor, where not observable from the Earth's rate, is "
                   "left at zero.");
  c.sections.push_back(results);

  CertificateSection adjust{"As found and as left",
                            {{"As found", TextOr(Get(found, "basis"), "-")},
                             {"As left", TextOr(Get(left, "basis"), "-")}},
                            {"Parameter", "As found", "As left", "U (k = 2)", "Tolerance", "Found", "Left"},
                            {},
                            {}};
  for (const Parameter& p : parameters) {
    const json& jf = Judged(found, p);
    const json& jl = Judged(left, p);
    const json& tol = jf.is_object() ? Get(jf, "tolerance") : Get(jl, "tolerance");
    const json& U = ValueIn(Get(u, "expanded"), p);
    adjust.rows.push_back({p.name, Printed(ValueIn(found, p), "-", U), Printed(ValueIn(left, p), "-", U),
                           Printed(U, "-", U), Printed(tol, "none"),
                           TextOr(Get(jf, "verdict"), "-"), TextOr(Get(jl, "verdict"), "-")});
  }
  if (Get(found, "error").is_string()) adjust.paragraphs.push_back("As found: " + Get(found, "error").get<std::string>());
  c.sections.push_back(adjust);

  CertificateSection conformity{"Statement of conformity", {}, {}, {}, {}};
  if (Get(found, "conformity").is_object() || Get(left, "conformity").is_object()) {
    const json& rule = Get(left, "conformity").is_object() ? Get(left, "conformity") : Get(found, "conformity");
    conformity.fields = {{"Decision rule", TextOr(Get(rule, "decision_rule"), "-")},
                         {"As found", VerdictText(found)},
                         {"As left", VerdictText(left)}};
    conformity.paragraphs.push_back(TextOr(Get(rule, "rule_text"), "-"));
  } else {
    conformity.paragraphs.push_back(
        "No statement of conformity: no profile with tolerances applies to this device.");
  }
  c.sections.push_back(conformity);

  CertificateSection budget{"Uncertainty", {}, {"Contribution", "Basis"}, {}, {}};
  for (const json& b : Get(u, "budget")) {
    budget.rows.push_back({TextOr(Get(b, "source"), "-"), TextOr(Get(b, "basis"), "-")});
  }
  budget.paragraphs.push_back(
      "The expanded uncertainty U is the combined standard uncertainty multiplied by the coverage "
      "factor k = " + Printed(Get(u, "coverage_factor"), "?") +
      ", which for a normal distribution corresponds to a coverage probability of about 95 %. "
      "It was evaluated according to JCGM 100:2008 (GUM).");
  c.sections.push_back(budget);

  c.sections.push_back(
      {"Statement", {}, {}, {},
       {"The results relate only to the item calibrated.",
        "This certificate shall not be reproduced except in full.",
        "Certificate " + c.number + " is issued once for run " + std::to_string(run.run_id) +
            "; its number is never reused."}});
  return c;
}

std::string CertificateHtml(const CertificateContent& c) {
  std::string h =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + Escape(c.title) +
      " " + Escape(c.number) +
      "</title><style>body{font:10pt 'DejaVu Sans',sans-serif;max-width:60em;margin:2em auto;}"
      "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #999;padding:2px 6px;"
      "text-align:left}th{background:#eee}dl{display:grid;grid-template-columns:max-content auto;"
      "gap:2px 1em}dt{font-weight:bold}@media print{body{margin:0}}</style></head><body>\n<h1>" +
      Escape(c.title) + "</h1>\n<p class=\"number\">" + Escape(c.number) + "</p>\n";
  for (const CertificateSection& s : c.sections) {
    h += "<section><h2>" + Escape(s.heading) + "</h2>\n";
    if (!s.fields.empty()) {
      h += "<dl>";
      for (const auto& [label, value] : s.fields) h += "<dt>" + Escape(label) + "</dt><dd>" + Escape(value) + "</dd>";
      h += "</dl>\n";
    }
    if (!s.columns.empty()) {
      h += "<table><thead><tr>";
      for (const std::string& col : s.columns) h += "<th>" + Escape(col) + "</th>";
      h += "</tr></thead><tbody>";
      for (const auto& row : s.rows) {
        h += "<tr>";
        for (const std::string& cell : row) h += "<td>" + Escape(cell) + "</td>";
        h += "</tr>";
      }
      h += "</tbody></table>\n";
    }
    for (const std::string& p : s.paragraphs) h += "<p>" + Escape(p) + "</p>\n";
    h += "</section>\n";
  }
  return h + "</body></html>\n";
}

}  // namespace imucal
