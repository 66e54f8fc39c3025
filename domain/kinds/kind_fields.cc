// Fields and options shared by kinds.
#include "domain/kinds/kind_fields.h"

#include "core/six_position.h"

namespace imucal::kinds {

using FieldType = FieldSpec::Type;
using nlohmann::json;

FieldSpec LatitudeField() {
  return {.name = "latitude_deg", .type = FieldType::kNumber, .bounds = kLatitudeBounds,
          .unit = "deg", .default_value = OptionNumber(kSeedLatitude_deg),
          .help = "the site's geodetic latitude, for local gravity and the Earth rate"};
}
FieldSpec HeightField() {
  return {.name = "height_m", .type = FieldType::kNumber, .bounds = kHeightBounds, .unit = "m",
          .default_value = OptionNumber(SixPositionOptions{}.height_m),
          .help = "the site's height above the WGS-84 ellipsoid"};
}
FieldSpec GravityField() {
  return {.name = "gravity_m_s2", .type = FieldType::kNumber, .bounds = kGravityBounds,
          .unit = "m/s2", .help = "measured local gravity, in place of WGS-84 normal gravity"};
}
FieldSpec OutlierThresholdField() {
  return {.name = "outlier_threshold", .type = FieldType::kNumber,
          .bounds = SummaryOptions::kOutlierThresholdBounds,
          .default_value = OptionNumber(SummaryOptions{}.outlier_threshold),
          .help = "Z-score beyond which a sample is dropped (0: off)"};
}
Result<LabContext> ReadLabContext(const RunInputs& in, const std::string& product_code) {
  if (!in.lab) return LabContext{};
  return in.lab(product_code);
}
FieldSpec FixtureUncertaintyField() {
  return {.name = "fixture_uncertainty_deg", .type = FieldType::kNumber,
          .bounds = UncertaintyInputs::kFixtureBounds, .unit = "deg",
          .default_value = OptionNumber(UncertaintyInputs{}.fixture_deg),
          .help = "standard uncertainty of each pose's (or mounting's) angle, for the budget"};
}
void ReadFixtureUncertainty(const RunFields& fields, UncertaintyInputs* inputs,
                            nlohmann::json* options) {
  if (const std::optional<double> fixture = fields.Number("fixture_uncertainty_deg")) {
    inputs->fixture_deg = *fixture;
    (*options)["fixture_uncertainty_deg"] = *fixture;
  }
}
FieldSpec AccelUnitField(bool counts) {
  FieldSpec f{.name = "accel_unit", .type = FieldType::kChoice, .choices = {"m/s2", "g"},
              .default_value = std::string(Name(InputUnits{}.accel)),
              .help = "the unit of the accelerometer's columns"};
  if (counts) f.choices.push_back("counts");
  return f;
}
FieldSpec GyroUnitField(bool counts) {
  FieldSpec f{.name = "gyro_unit", .type = FieldType::kChoice, .choices = {"rad/s", "deg/s"},
              .default_value = std::string(Name(InputUnits{}.gyro)),
              .help = "the unit of the gyroscope's columns"};
  if (counts) f.choices.push_back("counts");
  return f;
}

Site ReadSite(const RunFields& fields) {
  Site site;
  const std::optional<double> latitude = fields.Number("latitude_deg");
  site.latitude_deg = latitude.value_or(kSeedLatitude_deg);
  site.latitude_source = latitude ? "given" : "default";
  site.height_m = fields.Number("height_m").value_or(SixPositionOptions{}.height_m);
  site.gravity_m_s2 = fields.Number("gravity_m_s2");
  return site;
}

InputUnits ReadUnits(const RunFields& fields) {
  InputUnits units;
  if (fields.Text("accel_unit") == "g") units.accel = AccelUnit::kG;
  if (fields.Text("gyro_unit") == "deg/s") units.gyro = GyroUnit::kDegPerSecond;
  return units;
}

json CanonicalOptions(std::string_view kind, std::string_view mode, const Site& site,
                      const InputUnits& units, double outlier_threshold) {
  return {{"kind", kind},
          {"mode", mode},
          {"latitude_deg", site.latitude_deg},
          {"height_m", site.height_m},
          {"gravity_m_s2", site.gravity_m_s2 ? json(*site.gravity_m_s2) : json(nullptr)},
          {"gyro_unit", Name(units.gyro)},
          {"accel_unit", Name(units.accel)},
          {"outlier_threshold", outlier_threshold}};
}

void NoteSite(const Site& site, json* document) {
  (*document)["latitude_source"] = site.latitude_source;
  if (site.latitude_source == "default") {
    (*document)["warnings"].push_back(
        "latitude_deg was not given: the seed's 52.239 deg was used; local gravity (and the "
        "Earth rate) depend on it, by up to 0.5 % between the equator and the poles");
  }
}

}  // namespace imucal::kinds
