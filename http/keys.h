// API keys: "imk_<key_id>_<secret>". Only a SHA-256 of the secret is stored; a
// presented secret is compared with it in constant time.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "domain/digest.h"
#include "domain/store.h"

namespace imucal {

struct GeneratedKey {
  std::string token;  // shown once to the operator, never stored
  ApiKey record;      // what the store keeps
};
// A new key: 12 hex characters of id and 64 of secret, from the system's CSPRNG.
Result<GeneratedKey> GenerateKey(Scope scope, const std::string& name, double now_unix_s);

struct KeyToken {
  std::string key_id;
  std::string secret;
};
// Splits a presented token; nullopt when it does not have the key format.
std::optional<KeyToken> ParseKeyToken(std::string_view token);

// Whether `secret` hashes to the key's stored hash (constant-time comparison).
bool SecretMatches(const ApiKey& key, std::string_view secret);

}  // namespace imucal
