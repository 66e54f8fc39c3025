// Key generation, parsing and verification on SHA-256 (domain/digest.h), and
// OpenSSL's CSPRNG and constant-time comparison.
#include "http/keys.h"

#include <openssl/crypto.h>
#include <openssl/rand.h>

#include "domain/digest.h"

namespace imucal {
namespace {

constexpr std::string_view kPrefix = "imk_";
constexpr std::size_t kIdBytes = 6, kSecretBytes = 32;

bool IsHex(std::string_view s) {
  return s.find_first_not_of("0123456789abcdef") == std::string_view::npos;
}

}  // namespace

std::string_view Name(Scope scope) {
  switch (scope) {
    case Scope::kAdmin: return "admin";
    case Scope::kWrite: return "write";
    case Scope::kRead: break;
  }
  return "read";
}

Result<Scope> ParseScope(std::string_view name) {
  if (name == "read") return Scope::kRead;
  if (name == "write") return Scope::kWrite;
  if (name == "admin") return Scope::kAdmin;
  return Status::InvalidInput("scope '" + std::string(name) + "' is not one of read, write, admin");
}

Result<GeneratedKey> GenerateKey(Scope scope, const std::string& name, double now_unix_s) {
  unsigned char random[kIdBytes + kSecretBytes];
  if (RAND_bytes(random, sizeof random) != 1) {
    return Status::Internal("the system's random number generator failed");
  }
  const std::string id = LowerHex(random, kIdBytes);
  const std::string secret = LowerHex(random + kIdBytes, kSecretBytes);
  GeneratedKey key;
  key.token = std::string(kPrefix) + id + "_" + secret;
  key.record = ApiKey{id, name, scope, Sha256Hex(secret), now_unix_s, std::nullopt};
  return key;
}

std::optional<KeyToken> ParseKeyToken(std::string_view token) {
  if (token.substr(0, kPrefix.size()) != kPrefix) return std::nullopt;
  token.remove_prefix(kPrefix.size());
  if (token.size() != 2 * kIdBytes + 1 + 2 * kSecretBytes || token[2 * kIdBytes] != '_') {
    return std::nullopt;
  }
  KeyToken t{std::string(token.substr(0, 2 * kIdBytes)),
             std::string(token.substr(2 * kIdBytes + 1))};
  if (!IsHex(t.key_id) || !IsHex(t.secret)) return std::nullopt;
  return t;
}

bool SecretMatches(const ApiKey& key, std::string_view secret) {
  const std::string presented = Sha256Hex(secret);
  return presented.size() == key.secret_sha256.size() &&
         CRYPTO_memcmp(presented.data(), key.secret_sha256.data(), presented.size()) == 0;
}

}  // namespace imucal
