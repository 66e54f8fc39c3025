#include "domain/run_digest.h"

#include "domain/calibration_json.h"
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

RunDigest FromDocument(std::string_view kind_name, const json& doc) {
  RunDigest digest;
  digest.product_code = ProductCodeOf(doc);
  digest.as_found_failed = Failed(doc, "as_found");
  digest.as_left_failed = Failed(doc, "as_left");
  if (const RunKind* kind = FindKind(kind_name)) digest.drift = kind->DriftParameters(doc);
  return digest;
}

json ToJson(const RunDigest& digest) {
  return {{"product_code", digest.product_code},
          {"as_found_failed", digest.as_found_failed},
          {"as_left_failed", digest.as_left_failed},
          {"drift", digest.drift ? RunParametersJson(*digest.drift) : json(nullptr)}};
}

// What ToJson wrote; nullopt for anything else (the document is read instead).
std::optional<RunDigest> FromJson(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  const auto field = [&](const char* key) -> const json* {
    const auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
  };
  const json* product = field("product_code");
  const json* found = field("as_found_failed");
  const json* left = field("as_left_failed");
  const json* drift = field("drift");
  if (!product || !product->is_string() || !found || !found->is_boolean() || !left ||
      !left->is_boolean() || !drift) {
    return std::nullopt;
  }
  RunDigest digest{product->get<std::string>(), found->get<bool>(), left->get<bool>(), {}};
  if (!drift->is_null()) {
    Result<RunParameters> p = RunParametersFromJson(*drift, "a run's digest");
    if (!p.ok()) return std::nullopt;
    digest.drift = std::move(p.value());
  }
  return digest;
}

}  // namespace

std::string DigestJson(std::string_view kind, const json& document) {
  return Dump(ToJson(FromDocument(kind, document)));
}

RunDigest DigestOf(const StoredRun& run) {
  if (run.digest_json) {
    if (std::optional<RunDigest> stored = FromJson(*run.digest_json)) return std::move(*stored);
  }
  return FromDocument(run.kind, ParseWithoutDetail(run.calibration_json));
}

Status FillDigests(Store& store) {
  for (;;) {
    constexpr int kPage = 500;
    Result<std::vector<StoredRun>> runs = store.RunsWithoutDigest(kPage);
    if (!runs.ok()) return runs.status().WithContext("fill the runs' digests");
    for (const StoredRun& run : *runs) {
      const json doc = ParseWithoutDetail(run.calibration_json);
      if (Status s = store.SetDigest(run.run_id, DigestJson(run.kind, doc)); !s.ok()) {
        return s.WithContext("fill the digest of run " + std::to_string(run.run_id));
      }
    }
    if (static_cast<int>(runs->size()) < kPage) return Status::Ok();
  }
}

}  // namespace imucal
