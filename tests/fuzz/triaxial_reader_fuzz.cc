// libFuzzer target: any bytes through the "t x y z" reader.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/triaxial_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)imucal::ReadTriaxialText(text, "fuzz.mat", 1.0);
  return 0;
}
