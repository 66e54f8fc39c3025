// How the stores keep uploaded recordings: zlib-compressed (fast level), with
// their original size to inflate them back.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "core/status.h"

namespace imucal {

Result<std::string> CompressRawFile(std::string_view data);

// `size` is the original size; kInternal when the data does not inflate to it.
Result<std::string> DecompressRawFile(std::string_view zlib, std::size_t size);

// The same, for compressed bytes that come in pieces: each Add inflates a piece
// and hands what it gives to `out`, in pieces of at most 256 KiB; Finish checks
// that the whole inflated to `size`. An error from `out` ends the inflation.
class RawFileInflater {
 public:
  using Sink = std::function<Status(std::string_view piece)>;
  RawFileInflater(std::size_t size, Sink out);
  ~RawFileInflater();
  RawFileInflater(const RawFileInflater&) = delete;
  RawFileInflater& operator=(const RawFileInflater&) = delete;

  Status Add(std::string_view zlib);
  Status Finish();

 private:
  struct Stream;
  std::unique_ptr<Stream> stream_;
  const std::size_t size_;
  std::size_t inflated_ = 0;
  bool ended_ = false;
  Sink out_;
};

}  // namespace imucal
