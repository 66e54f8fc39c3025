// How the readers size their columns: the rows a text will have, estimated from
// its first rows (RowEstimate), and one reservation per column, on huge pages when
// large (ReserveColumn).
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace imucal::text {

// How many rows a text of `text_bytes` will have, from the length of its first
// rows: a reader counts its rows and, on the one that completes the sample,
// reserves its columns once, with a margin (capacity never touched costs no
// memory), instead of growing them by copying.
class RowEstimate {
 public:
  explicit RowEstimate(std::size_t text_bytes) : text_bytes_(text_bytes) {}

  // Counts a row of `bytes` (its newline included); true on the row after which
  // the columns are to be reserved for rows() rows.
  bool Count(std::size_t bytes) {
    if (rows_ >= kSampleRows) return false;
    bytes_ += bytes;
    return ++rows_ == kSampleRows && text_bytes_ > 0;
  }
  std::size_t rows() const {
    return static_cast<std::size_t>(1.1 * static_cast<double>(rows_) * static_cast<double>(text_bytes_) /
                                    static_cast<double>(bytes_)) + 16;
  }

 private:
  static constexpr std::size_t kSampleRows = 64;
  std::size_t text_bytes_;
  std::size_t rows_ = 0;
  std::size_t bytes_ = 0;
};

// Reserves a column for `rows` values. A large one is asked to be backed by huge
// pages (Linux's transparent huge pages, where enabled for such requests), the
// whole 2 MiB pages inside it: filling millions of samples then takes a page
// fault per 2 MiB instead of per 4 KiB.
inline void ReserveColumn(std::vector<double>* column, std::size_t rows) {
  column->reserve(rows);
#ifdef MADV_HUGEPAGE  // Linux; elsewhere the column takes pages as they come
  constexpr std::uintptr_t kHuge = 2 << 20;
  const std::size_t bytes = column->capacity() * sizeof(double);
  if (bytes < 4 * kHuge) return;
  const auto data = reinterpret_cast<std::uintptr_t>(column->data());
  const std::uintptr_t begin = (data + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (data + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

}  // namespace imucal::text
