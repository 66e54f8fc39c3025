// What a device's row in the fleet (its due date and status, its drift flags)
// reads of a stored run, typed. A run's document never changes once stored, so
// its digest is parsed once and kept, by run id and content hash: at most
// kDigestRuns of them (a few hundred bytes each), the one put longest ago dropped
// first. The fleet of 1000 devices is then composed without parsing a document
// again after a change.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "core/run_to_run.h"
#include "domain/store.h"

namespace imucal {

struct RunDigest {
  std::string product_code;                              // "" when the files named none
  bool as_found_failed = false, as_left_failed = false;  // the conformity verdict was "fail"
  std::optional<RunParameters> drift;  // its kind's DriftParameters (run id and time unset)
};

inline constexpr std::size_t kDigestRuns = 65536;

std::shared_ptr<const RunDigest> DigestOf(const StoredRun& run);

}  // namespace imucal
