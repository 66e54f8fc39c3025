// imucald's log: every line it writes is one JSON object, {"time", "level",
// "message", and fields}, so that `docker logs imucal | jq` reads all of it.
#pragma once

#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

namespace imucal {

enum class LogLevel { kInfo, kWarning, kError };

// Writes one line: the time (UTC, milliseconds), the level, the message and the
// fields, to the sink (stderr until SetLogSink).
void Log(LogLevel level, std::string_view message,
         std::initializer_list<std::pair<const char*, nlohmann::json>> fields = {});

// Where lines go, each with its '\n'. Set once, before other threads log.
void SetLogSink(std::function<void(std::string_view line)> sink);

// The same sink for lines made elsewhere (the access log's).
void WriteLogLine(std::string_view line);

}  // namespace imucal
