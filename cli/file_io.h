// File reading and writing for the CLI (core never touches the file system).
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "core/recording.h"
#include "core/status.h"
#include "core/xsens_reader.h"

namespace imucal::cli {

// A regular file opened for reading. Read hands its content to `consume` in
// pieces, read one after another into one buffer: a file of any size costs that
// buffer's memory, not its own, and no page of it is mapped.
class InputFile {
 public:
  static Result<InputFile> Open(const std::string& path);
  InputFile(InputFile&& other) noexcept;
  InputFile& operator=(InputFile&&) = delete;
  ~InputFile();

  std::size_t size() const { return size_; }
  // From the start at every call. Errors name the path; the first error `consume`
  // returns ends the reading.
  Status Read(const std::function<Status(std::string_view piece)>& consume) const;

 private:
  InputFile(std::string path, int fd, std::size_t size)
      : path_(std::move(path)), fd_(fd), size_(size) {}
  std::string path_;
  int fd_;
  std::size_t size_;
};

// The file at `path` read piece by piece by the reader `make(size)` gives (one of
// core's text readers: Add each piece, then Finish), its size in bytes known.
template <typename MakeReader>
auto ReadPiecewise(const std::string& path, const MakeReader& make)
    -> decltype(make(std::size_t{}).Finish()) {
  Result<InputFile> file = InputFile::Open(path);
  if (!file.ok()) return file.status();
  auto reader = make(file->size());
  if (Status s = file->Read([&](std::string_view piece) { return reader.Add(piece); }); !s.ok()) {
    return s;
  }
  return reader.Finish();
}

// An Xsens export or named-column CSV, read piece by piece (XsensTextReader).
Result<Recording> ReadRecording(const std::string& path, const InputUnits& units,
                                ReadColumns columns = {});

Result<std::string> ReadFile(const std::string& path);
Status WriteFile(const std::string& path, const std::string& content);

}  // namespace imucal::cli
