// How the stores keep uploaded recordings: zlib-compressed (fast level), with
// their original size to inflate them back.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "core/status.h"

namespace imucal {

Result<std::string> CompressRawFile(std::string_view data);

// `size` is the original size; kInternal when the data does not inflate to it.
Result<std::string> DecompressRawFile(std::string_view zlib, std::size_t size);

}  // namespace imucal
