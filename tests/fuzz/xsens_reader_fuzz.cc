// libFuzzer target: any bytes through the Xsens / CSV reader and, when they parse,
// the pose summary. Nothing may crash, hang or touch memory it does not own, and
// the text read in pieces (of a size the first byte picks) must give the same
// verdict and error as the whole text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/position_summary.h"
#include "core/xsens_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 64;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  imucal::Result<imucal::Recording> rec = imucal::ReadXsensText(text, "fuzz.txt", {});
  imucal::XsensTextReader reader("fuzz.txt", {}, {}, text.size());
  imucal::Status added;
  for (std::size_t at = 0; at < text.size() && added.ok(); at += piece) {
    added = reader.Add(text.substr(at, piece));
  }
  imucal::Result<imucal::Recording> pieces = reader.Finish();
  if (rec.ok() != pieces.ok() || (rec.ok() && rec->size() != pieces->size()) ||
      (!rec.ok() && rec.status().message() != pieces.status().message())) {
    std::abort();
  }
  if (rec.ok()) {
    imucal::SummaryOptions options;
    options.min_samples = 2;
    (void)imucal::SummarizePosition(*rec, options);
  }
  return 0;
}
