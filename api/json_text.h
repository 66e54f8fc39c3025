// JSON text of a document, the one way the service writes it: compact, with
// invalid UTF-8 in strings (file names clients sent) replaced, never thrown on.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace imucal {

inline std::string Dump(const nlohmann::json& document) {
  return document.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace imucal
