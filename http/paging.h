// Pages of a list (the `limit` and `cursor` query parameters), run cursors, and
// run ids as they appear in paths.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "domain/store.h"
#include "http/query.h"

namespace imucal {

struct PageRequest {
  int limit = 20;
  std::optional<std::string> cursor;  // as given; what it means is the list's
};

// `limit` (a whole number from 1 to max_limit, 20 when absent) and `cursor`;
// kMalformed naming the parameter.
Result<PageRequest> ReadPage(const QueryParams& query, int max_limit);

// A whole number as a path or query holds it (a run id, a limit): 1 to 18 decimal
// digits, no sign; nullopt otherwise.
std::optional<std::int64_t> ParseWholeNumber(std::string_view text);

// The cursor after `run` in a device's history (newest first), and back.
std::string EncodeRunCursor(const StoredRun& run);
Result<RunCursor> DecodeRunCursor(std::string_view text);

}  // namespace imucal
