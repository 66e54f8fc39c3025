// A request's query string (application/x-www-form-urlencoded, as a browser
// forms it), read the one way every route reads it.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace imucal {

using QueryParams = std::map<std::string, std::string, std::less<>>;

// The parameters of `raw` (the target after '?'), decoded. kMalformed for a
// parameter given twice, or one not in `known`, naming it and the known ones.
Result<QueryParams> ParseQuery(std::string_view raw, const std::vector<std::string_view>& known);

}  // namespace imucal
