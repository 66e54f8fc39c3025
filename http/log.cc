// The JSON-lines log.
#include "http/log.h"

#include <chrono>
#include <cstdio>

#include "domain/json_text.h"
#include "domain/rfc3339.h"

namespace imucal {
namespace {

std::function<void(std::string_view)>& Sink() {
  static std::function<void(std::string_view)> sink = [](std::string_view line) {
    std::fwrite(line.data(), 1, line.size(), stderr);
  };
  return sink;
}

}  // namespace

void SetLogSink(std::function<void(std::string_view line)> sink) { Sink() = std::move(sink); }

void WriteLogLine(std::string_view line) { Sink()(line); }

void Log(LogLevel level, std::string_view message,
         std::initializer_list<std::pair<const char*, nlohmann::json>> fields) {
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  nlohmann::json line = {{"time", FormatRfc3339(now, 3)},
                         {"level", level == LogLevel::kInfo      ? "info"
                                   : level == LogLevel::kWarning ? "warn"
                                                                 : "error"},
                         {"message", message}};
  for (const auto& [name, value] : fields) line[name] = value;
  WriteLogLine(Dump(line) + "\n");
}

}  // namespace imucal
