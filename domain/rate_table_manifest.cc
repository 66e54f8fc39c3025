// The rate-table manifest's parser (domain/rate_table_manifest.h).
#include "domain/rate_table_manifest.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "core/messages.h"

namespace imucal {
namespace {

// The commanded rates a manifest may name, deg/s.
constexpr double kMaxTableRate_deg_s = 10000;

}  // namespace

Result<std::vector<RateTableManifestEntry>> ParseRateTableManifest(const std::string& manifest_json,
                                                                   const std::string& where) {
  using nlohmann::json;
  const json doc = json::parse(manifest_json, nullptr, false);
  if (doc.is_discarded() || !doc.is_array() || doc.empty()) {
    return Status::Malformed(where + " must be a non-empty JSON array of {\"file\", "
                             "\"axis\", \"rate_deg_s\"}");
  }
  std::vector<RateTableManifestEntry> entries;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const json& e = doc[i];
    const std::string at = where + "[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("file") || !e["file"].is_string()) {
      return Status::Malformed(at + ".file must name a recording");
    }
    RateTableManifestEntry entry;
    entry.file = e["file"].get<std::string>();
    const std::optional<Orientation> axis =
        e.contains("axis") && e["axis"].is_string() ? ParseOrientation(e["axis"].get<std::string>())
                                                    : std::nullopt;
    if (!axis) {
      return Status::Malformed(at + ".axis must be one of +x -x +y -y +z -z (the IMU axis "
                               "pointing up along the table axis)");
    }
    entry.axis = *axis;
    if (!e.contains("rate_deg_s") || !e["rate_deg_s"].is_number()) {
      return Status::Malformed(at + ".rate_deg_s must be a number (the commanded rate, "
                               "counterclockwise seen from above)");
    }
    entry.rate_deg_s = e["rate_deg_s"].get<double>();
    if (!(std::abs(entry.rate_deg_s) <= kMaxTableRate_deg_s)) {
      return Status::InvalidInput(at + ".rate_deg_s: " + text::Format("%g", entry.rate_deg_s) +
                                  " is outside -10000 to 10000");
    }
    const auto same_file = [&](const RateTableManifestEntry& other) {
      return other.file == entry.file;
    };
    if (std::any_of(entries.begin(), entries.end(), same_file)) {
      return Status::Malformed(at + ": file " + text::Quote(entry.file) + " is listed twice");
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

}  // namespace imucal
