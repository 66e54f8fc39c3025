// printf-style message formatting.
#include "core/messages.h"

#include <cstdarg>
#include <cstdio>

namespace imucal::text {

std::string Format(const char* fmt, ...) {
  char buf[256];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

}  // namespace imucal::text
