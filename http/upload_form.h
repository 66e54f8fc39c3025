// What an upload (POST /v1/devices/{serial}/runs) or a calibration request (POST
// /v1/calibrate) asks for, read from either of its forms: multipart/form-data
// (each recording a part with a filename, each field a part without) or
// application/json (pose summaries and fields); and the run computed from it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "domain/run_kind.h"

namespace imucal {

struct FormPart {
  std::string_view name, filename, content;  // filename empty: a field
};

struct UploadRequest {
  const RunKind* kind = nullptr;
  RunFields fields;
  std::vector<RawFile> files;              // the recordings, in the order sent
  std::vector<PositionSummary> summaries;  // pose summaries (application/json)
  nlohmann::json summary_identity;         // what of the summaries the result depends on
};

// Errors name the part or field: kMalformed for an unknown field or kind, a field
// given twice, two recordings with one name, no recordings; kInvalidInput for a
// value out of bounds.
Result<UploadRequest> ReadMultipartUpload(const std::vector<FormPart>& parts);
Result<UploadRequest> ReadJsonUpload(std::string_view body);

struct ComputedUpload {
  ComputedRun run;
  nlohmann::json inputs;       // {options, files [{name, size, sha256}]} or {options, positions}
  std::string content_sha256;  // of the options and the inputs' content (files in any order)
};

// Runs the request's kind on it, with `lab` for the device's lab record (empty
// for /v1/calibrate). Errors are the kind's (kInvalidInput: the data cannot be
// calibrated, naming the file) or lab's (the store).
Result<ComputedUpload> ComputeUpload(const UploadRequest& request, const LabContextSource& lab);

}  // namespace imucal
