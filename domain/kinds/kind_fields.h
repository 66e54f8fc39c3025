// What several kinds read alike: the site (latitude, height, gravity, and where
// each came from), the input units, the outlier threshold, and the canonical
// options a run is stored and hashed with.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/uncertainty.h"
#include "core/units.h"
#include "domain/run_fields.h"
#include "domain/run_kind.h"

namespace imucal::kinds {

// The field specs shared by kinds, with their bounds.
FieldSpec LatitudeField();         // latitude_deg, -90..90
FieldSpec HeightField();           // height_m (above the WGS-84 ellipsoid)
FieldSpec GravityField();          // gravity_m_s2
FieldSpec OutlierThresholdField(); // outlier_threshold, 0: off
FieldSpec AccelUnitField(bool counts);  // accel_unit: m/s2, g (and counts)
FieldSpec GyroUnitField(bool counts);   // gyro_unit: rad/s, deg/s (and counts)
// fixture_uncertainty_deg: the uncertainty budget's orientation term.
FieldSpec FixtureUncertaintyField();

// What the device is held to and was using, from the request's source (none for
// /v1/calibrate), for recordings that name `product_code`.
Result<LabContext> ReadLabContext(const RunInputs& in, const std::string& product_code);

// fixture_uncertainty_deg into the budget's inputs and, when given, the options.
void ReadFixtureUncertainty(const RunFields& fields, UncertaintyInputs* inputs,
                            nlohmann::json* options);

// The site of a run. A latitude that was not given is the seed's 52.239° and is
// recorded as defaulted ("latitude_source": "default"), with a warning: local
// gravity and the Earth rate depend on it.
struct Site {
  double latitude_deg = 0;
  std::string latitude_source;  // "given" or "default"
  double height_m = 0;
  std::optional<double> gravity_m_s2;  // measured, when given
};
Site ReadSite(const RunFields& fields);

// accel_unit and gyro_unit; "counts" reads as the SI unit here (kinds that take
// counts look at the text themselves).
InputUnits ReadUnits(const RunFields& fields);

// The options every stored run carries (kind, mode, latitude_deg, height_m,
// gravity_m_s2, gyro_unit, accel_unit, outlier_threshold), defaults applied: the
// form the content hash has always been taken over, so that a re-upload of the
// same files is recognised across versions. Kinds add their own.
nlohmann::json CanonicalOptions(std::string_view kind, std::string_view mode, const Site& site,
                                const InputUnits& units, double outlier_threshold);

// Adds the site's provenance to a calibration document: latitude_source, and a
// warning in "warnings" when the latitude was defaulted.
void NoteSite(const Site& site, nlohmann::json* document);

}  // namespace imucal::kinds
