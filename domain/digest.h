// SHA-256 digests (OpenSSL), as lower-case hex: the content hash of a run, a
// lookup's ETag, a stored key's secret.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace imucal {

std::string Sha256Hex(std::string_view data);

// Bytes as lower-case hex, two digits each.
std::string LowerHex(const unsigned char* data, std::size_t size);

}  // namespace imucal
