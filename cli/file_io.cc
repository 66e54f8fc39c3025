// File reading and writing with errors that name the path.
#include "cli/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace imucal::cli {
namespace {

// Small enough to be reused from the heap by the next file, large enough that a
// system call moves hundreds of lines.
constexpr std::size_t kPieceBytes = 64 * 1024;

}  // namespace

Result<InputFile> InputFile::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::InvalidInput(path + ": cannot open: " + std::strerror(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return Status::InvalidInput(path + ": not a regular file");
  }
  return InputFile(path, fd, static_cast<std::size_t>(st.st_size));
}

InputFile::InputFile(InputFile&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_), size_(other.size_) {
  other.fd_ = -1;
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

Status InputFile::Read(const std::function<Status(std::string_view piece)>& consume) const {
  const std::unique_ptr<char[]> buffer(new char[kPieceBytes]);
  for (off_t offset = 0;;) {
    const ssize_t n = ::pread(fd_, buffer.get(), kPieceBytes, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::InvalidInput(path_ + ": cannot read: " + std::strerror(errno));
    if (n == 0) return Status::Ok();
    offset += n;
    if (Status s = consume(std::string_view(buffer.get(), static_cast<std::size_t>(n))); !s.ok()) {
      return s;
    }
  }
}

Result<Recording> ReadRecording(const std::string& path, const InputUnits& units,
                                ReadColumns columns) {
  return ReadPiecewise(path, [&](std::size_t size) {
    return XsensTextReader(path, units, columns, size);
  });
}

Result<std::string> ReadFile(const std::string& path) {
  Result<InputFile> file = InputFile::Open(path);
  if (!file.ok()) return file.status();
  std::string content;
  content.reserve(file->size());
  Status s = file->Read([&](std::string_view piece) {
    content.append(piece);
    return Status::Ok();
  });
  if (!s.ok()) return s;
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
