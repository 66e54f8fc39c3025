// libFuzzer target: any bytes through the Xsens / CSV reader and, when they parse,
// the pose summary. Nothing may crash, hang or touch memory it does not own.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/position_summary.h"
#include "core/xsens_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  imucal::Result<imucal::Recording> rec = imucal::ReadXsensText(text, "fuzz.txt", {});
  if (rec.ok()) {
    imucal::SummaryOptions options;
    options.min_samples = 2;
    (void)imucal::SummarizePosition(*rec, options);
  }
  return 0;
}
