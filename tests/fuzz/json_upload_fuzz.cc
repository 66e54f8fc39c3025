// libFuzzer target: any bytes as the JSON body of an upload (pose summaries and
// fields), and when it reads, the run computed from it (with its lab record:
// uncertainty, as found and as left with no correction).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "http/upload_form.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  imucal::Result<imucal::UploadRequest> request = imucal::ReadJsonUpload(body);
  if (request.ok()) (void)imucal::ComputeUpload(*request, nullptr);  // no device behind it
  return 0;
}
