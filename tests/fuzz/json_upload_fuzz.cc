// libFuzzer target: any bytes as the JSON body of an upload (pose summaries and
// fields), and when it parses, the calibration computed from it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "api/calibration_request.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string body(reinterpret_cast<const char*>(data), size);
  imucal::Result<imucal::CalibrationRequest> request = imucal::ParseJsonRequest(body);
  if (request.ok()) (void)imucal::Compute(*request);
  return 0;
}
