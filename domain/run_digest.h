// What a device's row in the fleet (its due date and status, its drift flags) and
// the drift route read of a stored run, typed. It is made from the calibration
// document when the run is stored and kept beside it (calibrations.digest,
// migration 0007), so reading it parses a few hundred bytes, not the document.
// Runs stored before that migration get theirs when a store is opened.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/run_to_run.h"
#include "domain/store.h"

namespace imucal {

struct RunDigest {
  std::string product_code;                              // "" when the files named none
  bool as_found_failed = false, as_left_failed = false;  // the conformity verdict was "fail"
  std::optional<RunParameters> drift;  // its kind's DriftParameters (run id and time unset)
};

// The stored digest of a run of `kind` whose calibration document is `document`.
std::string DigestJson(std::string_view kind, const nlohmann::json& document);

// The run's digest, read from the stored one; from its document when it has none
// (stored by an older imucald since this store was opened).
RunDigest DigestOf(const StoredRun& run);

// Stores the digest of every run that has none, a page at a time: the data part
// of migration 0007, which SQL cannot compute.
Status FillDigests(Store& store);

}  // namespace imucal
