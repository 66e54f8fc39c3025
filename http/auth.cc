// Keys, scopes and the key cache.
#include "http/auth.h"

#include "http/edge_status.h"
#include "http/http_head.h"
#include "http/keys.h"

namespace imucal {
namespace {

Status NeedsKey(Scope needed) {
  return Status::Of(edge::kUnauthenticated,
                    "this request needs an API key with scope " + std::string(Name(needed)) +
                        ": send Authorization: Bearer <key>");
}

Status InvalidKey(const std::string& why) {
  return Status::Of(edge::kUnauthenticated, why);
}

// The token of "Bearer <token>": the scheme in any case, then one or more spaces.
std::optional<std::string_view> BearerToken(std::string_view header) {
  constexpr std::string_view kScheme = "Bearer";
  if (header.size() <= kScheme.size() || !EqualsNoCase(header.substr(0, kScheme.size()), kScheme) ||
      header[kScheme.size()] != ' ') {
    return std::nullopt;
  }
  const std::size_t token = header.find_first_not_of(' ', kScheme.size());
  if (token == std::string_view::npos) return std::nullopt;
  return header.substr(token);
}

}  // namespace

Result<std::string> Auth::Check(const ApiKey* key, const std::string& secret, Scope needed) {
  static const ApiKey kNobody = [] {
    ApiKey nobody;
    nobody.secret_sha256.assign(64, '0');
    return nobody;
  }();
  const bool matches = SecretMatches(key ? *key : kNobody, secret);  // hashed either way
  if (key == nullptr || key->revoked_at_unix_s || !matches) {
    return InvalidKey("the API key is not valid: unknown, revoked, or mistyped");
  }
  if (static_cast<int>(key->scope) < static_cast<int>(needed)) {
    return Status::Of(edge::kPermissionDenied,
                      "key " + key->key_id + " has scope " + std::string(Name(key->scope)) +
                          "; this request needs " + std::string(Name(needed)));
  }
  return key->key_id;
}

std::optional<Result<std::string>> Auth::AuthorizeFromMemory(
    std::optional<std::string_view> authorization, Scope needed, bool get_route,
    std::int64_t version) {
  if (!authorization) {
    if (get_route && needed == Scope::kRead && anonymous_read_) return Result<std::string>("anonymous");
    return Result<std::string>(NeedsKey(needed));
  }
  const std::optional<std::string_view> bearer = BearerToken(*authorization);
  if (!bearer) return Result<std::string>(InvalidKey("the Authorization header must be 'Bearer <key>'"));
  const std::optional<KeyToken> token = ParseKeyToken(*bearer);
  if (!token) {
    return Result<std::string>(
        InvalidKey("the API key is malformed (keys look like imk_<id>_<secret>)"));
  }
  if (const std::optional<ApiKey> cached = cache_.Get(version, token->key_id)) {
    return Check(&*cached, token->secret, needed);
  }
  if (unknown_.Get(version, token->key_id)) return Check(nullptr, token->secret, needed);
  return std::nullopt;
}

Result<std::string> Auth::Authorize(std::optional<std::string_view> authorization, Scope needed,
                                    bool get_route, std::int64_t version) {
  if (std::optional<Result<std::string>> known =
          AuthorizeFromMemory(authorization, needed, get_route, version)) {
    return std::move(*known);
  }
  // A well-formed key that is not cached.
  const std::optional<KeyToken> token = ParseKeyToken(*BearerToken(*authorization));
  Result<std::optional<ApiKey>> key = keys_.FindKey(token->key_id);
  if (!key.ok()) {
    // The database unreachable: nobody can revoke the key through it either; a key
    // this replica knew is checked as it knew it, so that lookups go on answering.
    if (key.status().code() != StatusCode::kUnavailable) return key.status();
    const std::optional<ApiKey> known = cache_.LastKnown(token->key_id);
    if (!known) return key.status();
    return Check(&*known, token->secret, needed);
  }
  if (*key) {
    cache_.Put(version, token->key_id, **key);
  } else {
    unknown_.Put(version, token->key_id, true);
  }
  return Check(key->has_value() ? &**key : nullptr, token->secret, needed);
}

Reply Auth::Refusal(const Status& status, bool key_sent) {
  Reply r = Problem(status);
  if (status.code() == edge::kUnauthenticated && key_sent) {
    for (auto& [name, value] : r.headers) {
      if (name == "WWW-Authenticate") value += ", error=\"invalid_token\"";
    }
  }
  return r;
}

}  // namespace imucal
