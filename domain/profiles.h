// Profiles: what a device model, and each device, is held to (tolerances and
// their decision rule, calibration interval, temperature coefficients for the
// uncertainty budget, owner, notes). A device inherits its model's profile (its
// own profile's "model", else the product code in its recordings) and overrides
// any member of it. Stored as versions (Store::AddProfileVersion): a change is a
// new version, with who made it and when.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/adjustment.h"
#include "core/status.h"
#include "domain/store.h"

namespace imucal {

// Symmetric tolerances of the errors a run finds, SI (scale factors as a fraction).
struct Tolerances {
  std::optional<double> accel_bias_m_s2, accel_scale_factor, accel_misalignment_rad;
  std::optional<double> gyro_bias_rad_s, gyro_scale_factor;
  std::optional<double> gyro_misalignment_rad;  // judged where a run reports it (rate table)
  // Upper limits of the noise terms an Allan run reads (core/allan.h), in its SI
  // units: random walk, bias instability, rate random walk.
  std::array<std::optional<double>, 3> accel_noise, gyro_noise;
};

struct Profile {
  std::optional<std::string> model;  // a device's: the model profile it inherits
  std::string owner, notes;
  std::optional<int> calibration_interval_days;
  DecisionRule decision_rule = DecisionRule::kSimple;
  Tolerances tolerances;
  std::optional<double> accel_bias_tempco_m_s2_per_c, gyro_bias_tempco_rad_s_per_c;
};

// The document a client sends (POST .../profile) checked and in canonical form:
// {model (devices only), owner, notes, calibration_interval_days, decision_rule,
// tolerances {accelerometer {bias_m_s2, scale_factor, misalignment_rad},
// gyroscope {bias_rad_s, scale_factor, misalignment_rad}, and for each sensor the
// noise terms random_walk, bias_instability, rate_random_walk}, temperature_coefficients
// {accelerometer_bias_m_s2_per_c, gyroscope_bias_rad_s_per_c}}, every member
// optional. kMalformed names the field (and the line and column of a JSON syntax
// error); kInvalidInput a value out of bounds.
Result<nlohmann::json> ReadProfileDocument(std::string_view body, bool device);

// "model:<product code>", "device:<serial>".
std::string ModelSubject(const std::string& product_code);
std::string DeviceSubject(const std::string& serial);

// A device's profile as it applies: its model's newest version with its own
// newest version's members over it, and which versions those were
// ({model: {subject, version} | null, device: {...} | null}).
struct EffectiveProfile {
  Profile profile;
  nlohmann::json document;  // the merged document
  nlohmann::json sources;
};

// The product code a stored calibration document names (its recordings' header),
// "" when none: the model whose profile a device without its own "model" inherits.
std::string ProductCodeOf(const nlohmann::json& document);

// nullopt when neither the device nor its model has a profile. `product_code` is
// the model its recordings name, used when the device's own profile names none.
Result<std::optional<EffectiveProfile>> DeviceProfile(Store& store, const std::string& serial,
                                                      const std::string& product_code);

// {subject, current {version, profile, actor, created_at} | null, versions [...]}
// newest first.
nlohmann::json ProfileHistoryJson(const std::string& subject,
                                  const std::vector<ProfileVersion>& versions);

}  // namespace imucal
