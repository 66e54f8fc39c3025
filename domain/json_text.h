// JSON text of a document, the one way the service writes it: compact, with
// invalid UTF-8 in strings (file names clients sent) replaced, never thrown on.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace imucal {

inline std::string Dump(const nlohmann::json& document) {
  return document.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// A stored calibration document without its per-pose data, uncertainty budget and
// profile (most of its bytes), discarded as they are read, never built: what the
// summaries over many runs (drift, the fleet) need. Discarded (is_discarded())
// when the text is not JSON.
inline nlohmann::json ParseWithoutDetail(const std::string& text) {
  using nlohmann::json;
  const json::parser_callback_t skip = [](int depth, json::parse_event_t event, json& parsed) {
    if (depth != 1 || event != json::parse_event_t::key) return true;
    const std::string& key = parsed.get_ref<const std::string&>();
    return key != "positions" && key != "uncertainty" && key != "profile";
  };
  return json::parse(text, skip, false);
}

}  // namespace imucal
