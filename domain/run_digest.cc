#include "domain/run_digest.h"

#include <mutex>

#include "domain/bounded_map.h"
#include "domain/json_text.h"
#include "domain/profiles.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// Whether the document's `block` (as_found, as_left) was judged out of tolerance.
bool Failed(const json& doc, const char* block) {
  const json::json_pointer verdict("/" + std::string(block) + "/conformity/verdict");
  return doc.is_object() && doc.contains(verdict) && doc[verdict] == "fail";
}

std::shared_ptr<const RunDigest> Parse(const StoredRun& run) {
  const json doc = ParseWithoutDetail(run.calibration_json);
  auto digest = std::make_shared<RunDigest>();
  digest->product_code = ProductCodeOf(doc);
  digest->as_found_failed = Failed(doc, "as_found");
  digest->as_left_failed = Failed(doc, "as_left");
  if (const RunKind* kind = FindKind(run.kind)) digest->drift = kind->DriftParameters(doc);
  return digest;
}

}  // namespace

std::shared_ptr<const RunDigest> DigestOf(const StoredRun& run) {
  static std::mutex mutex;
  static std::atomic<std::uint64_t> evictions{0};
  static BoundedMap<std::shared_ptr<const RunDigest>> digests(kDigestRuns, &evictions);
  // The content hash too: another database at the same path numbers its runs anew.
  const std::string key = std::to_string(run.run_id) + ":" + run.content_sha256;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (std::optional<std::shared_ptr<const RunDigest>> kept = digests.Find(key)) return *kept;
  }
  std::shared_ptr<const RunDigest> digest = Parse(run);
  std::lock_guard<std::mutex> lock(mutex);
  digests.Put(key, digest);
  return digest;
}

}  // namespace imucal
