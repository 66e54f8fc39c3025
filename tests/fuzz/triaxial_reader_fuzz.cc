// libFuzzer target: any bytes through the "t x y z" reader, whole and in pieces (of
// a size the first byte picks): nothing may crash, and both give the same verdict.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/triaxial_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 64;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  imucal::Result<imucal::TriaxialSeries> whole = imucal::ReadTriaxialText(text, "fuzz.mat", 1.0);
  imucal::TriaxialTextReader reader("fuzz.mat", 1.0, text.size());
  imucal::Status added;
  for (std::size_t at = 0; at < text.size() && added.ok(); at += piece) {
    added = reader.Add(text.substr(at, piece));
  }
  imucal::Result<imucal::TriaxialSeries> pieces = reader.Finish();
  if (whole.ok() != pieces.ok() || (whole.ok() && whole->size() != pieces->size()) ||
      (!whole.ok() && whole.status().message() != pieces.status().message())) {
    std::abort();
  }
  return 0;
}
