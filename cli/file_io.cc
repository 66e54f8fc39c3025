// File reading and writing with errors that name the path.
#include "cli/file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace imucal::cli {

Result<std::string> ReadFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return Status::InvalidInput(path + ": cannot open: " + std::strerror(errno));
  }
  std::string content;
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) content.append(buf, n);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) return Status::InvalidInput(path + ": read error");
  return content;
}

Status WriteFile(const std::string& path, const std::string& content) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    return Status::InvalidInput(path + ": cannot create: " + std::strerror(errno));
  }
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size();
  if (std::fclose(f) != 0 || !ok) return Status::InvalidInput(path + ": write failed");
  return Status::Ok();
}

}  // namespace imucal::cli
