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

struct RawFileInflater::Stream {
  z_stream z{};
  bool open = false;
  std::string buffer = std::string(256u << 10, '\0');
};

RawFileInflater::RawFileInflater(std::size_t size, Sink out)
    : stream_(std::make_unique<Stream>()), size_(size), out_(std::move(out)) {
  stream_->open = inflateInit(&stream_->z) == Z_OK;
}

RawFileInflater::~RawFileInflater() {
  if (stream_->open) inflateEnd(&stream_->z);
}

Status RawFileInflater::Add(std::string_view zlib) {
  const Status broken = Status::Internal("zlib: a stored recording does not inflate to its size");
  if (!stream_->open) return broken;
  z_stream& z = stream_->z;
  std::string& buffer = stream_->buffer;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(zlib.data()));
  z.avail_in = static_cast<uInt>(zlib.size());
  // Until the piece is used up and zlib holds no more output for a full buffer.
  do {
    z.next_out = reinterpret_cast<Bytef*>(buffer.data());
    z.avail_out = static_cast<uInt>(buffer.size());
    const int rc = inflate(&z, Z_NO_FLUSH);
    if (rc == Z_BUF_ERROR && z.avail_in == 0) break;  // needs the next piece
    if (rc != Z_OK && rc != Z_STREAM_END) return broken;
    ended_ = rc == Z_STREAM_END;
    const std::size_t n = buffer.size() - z.avail_out;
    inflated_ += n;
    if (inflated_ > size_ || (ended_ && z.avail_in > 0)) return broken;
    if (n > 0) {
      if (Status s = out_(std::string_view(buffer.data(), n)); !s.ok()) return s;
    }
  } while (!ended_ && (z.avail_in > 0 || z.avail_out == 0));
  return Status::Ok();
}

Status RawFileInflater::Finish() {
  if (!ended_ || inflated_ != size_) {
    return Status::Internal("zlib: a stored recording does not inflate to its size");
  }
  return Status::Ok();
}

}  // namespace imucal
