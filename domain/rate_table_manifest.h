// The manifest of a rate-table run: which recording is which step (the IMU axis
// up along the table's axis and the commanded rate), as JSON
// [{"file": ..., "axis": "+z", "rate_deg_s": 30}, ...]. The upload form's field
// `manifest` and `imucal ratetable --manifest FILE` read it here.
#ifndef IMUCAL_API_RATE_TABLE_MANIFEST_H_
#define IMUCAL_API_RATE_TABLE_MANIFEST_H_

#include <string>
#include <vector>

#include "core/orientation.h"
#include "core/status.h"

namespace imucal {

struct RateTableManifestEntry {
  std::string file;      // as the manifest names it
  Orientation axis;      // the IMU axis pointing up along the table axis
  double rate_deg_s = 0; // commanded, counterclockwise seen from above; 0: a static step
};

// The entries of `manifest_json`, at least one, no file twice, every rate within
// ±10000 deg/s. Errors name the entry as `where`[i] (`where` is e.g.
// "field manifest" or "steps.json: manifest").
Result<std::vector<RateTableManifestEntry>> ParseRateTableManifest(const std::string& manifest_json,
                                                                   const std::string& where);

}  // namespace imucal

#endif  // IMUCAL_API_RATE_TABLE_MANIFEST_H_
