// Whole-file reads and writes for the CLI (core never touches the file system).
#pragma once

#include <string>

#include "core/status.h"

namespace imucal::cli {

Result<std::string> ReadFile(const std::string& path);
Status WriteFile(const std::string& path, const std::string& content);

}  // namespace imucal::cli
