// Query strings.
#include "http/query.h"

#include <algorithm>

#include "core/messages.h"
#include "http/http_head.h"

namespace imucal {

Result<QueryParams> ParseQuery(std::string_view raw, const std::vector<std::string_view>& known) {
  QueryParams params;
  for (std::size_t pos = 0; pos < raw.size();) {
    const std::size_t amp = std::min(raw.find('&', pos), raw.size());
    const std::string_view pair = raw.substr(pos, amp - pos);
    pos = amp + 1;
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    std::string name = PercentDecode(pair.substr(0, eq), true);
    std::string value = eq == std::string_view::npos ? "" : PercentDecode(pair.substr(eq + 1), true);
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      return Status::Malformed("query parameter " + text::Quote(name) + " is not one this route " +
                               "takes" + (list.empty() ? std::string(" (it takes none)")
                                                       : " (it takes " + list + ")"));
    }
    if (!params.emplace(std::move(name), std::move(value)).second) {
      return Status::Malformed("query parameter " + std::string(pair.substr(0, eq)) +
                               " is given twice");
    }
  }
  return params;
}

}  // namespace imucal
