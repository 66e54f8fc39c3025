// zlib for the stored recordings.
#include "server/raw_file_codec.h"

#include <zlib.h>

namespace imucal {

Result<std::string> CompressRawFile(std::string_view data) {
  uLongf size = compressBound(data.size());
  std::string out(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                reinterpret_cast<const Bytef*>(data.data()), data.size(), Z_BEST_SPEED) != Z_OK) {
    return Status::Internal("zlib: compressing an uploaded file failed");
  }
  out.resize(size);
  out.shrink_to_fit();  // held while the upload waits for the write lock
  return out;
}

Result<std::string> DecompressRawFile(std::string_view zlib, std::size_t size) {
  std::string out(size, '\0');
  uLongf inflated = out.size();
  if (uncompress(reinterpret_cast<Bytef*>(out.data()), &inflated,
                 reinterpret_cast<const Bytef*>(zlib.data()), zlib.size()) != Z_OK ||
      inflated != out.size()) {
    return Status::Internal("zlib: a stored recording does not inflate to its size");
  }
  return out;
}

}  // namespace imucal
