// Who a request comes from and whether it may do what it asks: Bearer keys
// (RFC 6750, the scheme name case-insensitive as RFC 9110 §11.1 says), scopes,
// anonymous reads, and the cache of keys already checked.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "domain/store.h"
#include "domain/versioned_cache.h"
#include "http/problem.h"

namespace imucal {

class Auth {
 public:
  // `anonymous_read`: GET routes that need scope read answer without a key.
  Auth(KeyStore& keys, bool anonymous_read) : keys_(keys), anonymous_read_(anonymous_read) {}

  // The caller's key id, or "anonymous" for an allowed anonymous read. Errors:
  // kUnauthenticated (no key, or a malformed, unknown or revoked one),
  // kPermissionDenied (a key without `needed`), or the store's. `get_route`: the
  // request only reads (GET or HEAD), which anonymous_read may open. `version`:
  // the store's change version, which the key cache is kept at. While the store
  // is unavailable, a key is checked as this process last read it.
  Result<std::string> Authorize(std::optional<std::string_view> authorization, Scope needed,
                                bool get_route, std::int64_t version);

  // The same from the cache alone: nullopt when it would need to read the store.
  // Key ids found unknown are cached too, and every refusal hashes the secret: an
  // unknown id is refused through the same work as a known id with a wrong secret,
  // so the time of a refusal does not tell which ids exist.
  std::optional<Result<std::string>> AuthorizeFromMemory(
      std::optional<std::string_view> authorization, Scope needed, bool get_route,
      std::int64_t version);

  // The 401 or 403 for a refusal; a 401 for a key that was sent says so in
  // WWW-Authenticate (error="invalid_token").
  static Reply Refusal(const Status& status, bool key_sent);

 private:
  Result<std::string> Check(const ApiKey* key, const std::string& secret, Scope needed);

  KeyStore& keys_;
  const bool anonymous_read_;
  VersionedCache<ApiKey> cache_{1024};
  // Ids the store did not have at a version; apart from cache_, so that a client
  // sending many made-up ids evicts no real key.
  VersionedCache<bool> unknown_{1024};
};

}  // namespace imucal
