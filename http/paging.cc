// Paging and run ids.
#include "http/paging.h"

#include <charconv>
#include <cmath>

#include "core/messages.h"

namespace imucal {

std::optional<std::int64_t> ParseWholeNumber(std::string_view text) {
  if (text.empty() || text.size() > 18 ||
      text.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  std::int64_t id = 0;
  std::from_chars(text.data(), text.data() + text.size(), id);  // 18 digits cannot overflow
  return id;
}

Result<PageRequest> ReadPage(const QueryParams& query, int max_limit) {
  PageRequest page;
  if (const auto it = query.find("limit"); it != query.end()) {
    const std::optional<std::int64_t> limit = ParseWholeNumber(it->second);
    if (!limit || *limit < 1 || *limit > max_limit) {
      return Status::Malformed("query parameter limit: " + text::Quote(it->second) +
                               " must be a whole number from 1 to " + std::to_string(max_limit));
    }
    page.limit = static_cast<int>(*limit);
  }
  if (const auto it = query.find("cursor"); it != query.end()) page.cursor = it->second;
  return page;
}

std::string EncodeRunCursor(const StoredRun& run) {
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof buf, run.recorded_at_unix_s).ptr;  // shortest exact
  return std::to_string(run.run_id) + ":" + std::string(buf, end);
}

Result<RunCursor> DecodeRunCursor(std::string_view text) {
  const auto bad = [&] {
    return Status::Malformed("query parameter cursor: " + text::Quote(text) +
                             " is not a cursor this server returned");
  };
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return bad();
  const std::optional<std::int64_t> id = ParseWholeNumber(text.substr(0, colon));
  const std::string_view time = text.substr(colon + 1);
  double t = 0;
  const auto [end, error] = std::from_chars(time.data(), time.data() + time.size(), t);
  if (!id || time.empty() || error != std::errc() || end != time.data() + time.size() ||
      !std::isfinite(t)) {
    return bad();
  }
  return RunCursor{t, *id};
}

}  // namespace imucal
