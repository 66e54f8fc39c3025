// Whole-file reads and writes for the CLI (core never touches the file system).
#pragma once

#include <string>
#include <string_view>

#include "core/status.h"

namespace imucal::cli {

// A file's content, mapped read-only: no copy of a recording is made before parsing.
class MappedFile {
 public:
  static Result<MappedFile> Open(const std::string& path);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&&) = delete;
  ~MappedFile();

  std::string_view text() const { return {static_cast<const char*>(data_), size_}; }

 private:
  MappedFile(void* data, std::size_t size) : data_(data), size_(size) {}
  void* data_;
  std::size_t size_;
};

Result<std::string> ReadFile(const std::string& path);
Status WriteFile(const std::string& path, const std::string& content);

}  // namespace imucal::cli
