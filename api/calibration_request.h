// A calibration request as the API receives it (multipart recordings or JSON pose
// summaries plus option fields), and the calibration computed from it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "api/http.h"
#include <nlohmann/json.hpp>

#include "api/store.h"
#include "core/position_summary.h"
#include "core/six_position.h"

namespace imucal {

struct CalibrationRequest {
  std::string kind = "six_position";
  SixPositionOptions calibration;
  SummaryOptions summary;
  InputUnits units;
  std::optional<double> recorded_at_unix_s;
  std::string operator_name, rig, notes;
  std::vector<RawFile> files;              // multipart: one per recording
  std::vector<PositionSummary> summaries;  // JSON: one per pose, when there are no files
};

// Parses a multipart/form-data or application/json body. Errors (kInvalidInput)
// name the field or part: an unknown field, a number that is not one, bad JSON.
// A multipart part with a filename is a recording; one without is a field.
Result<CalibrationRequest> ParseMultipartRequest(const httplib::MultipartFormDataMap& parts);
Result<CalibrationRequest> ParseJsonRequest(const std::string& body);

struct ComputedCalibration {
  SixPositionCalibration calibration;
  nlohmann::json document;     // ToJson(calibration)
  nlohmann::json inputs;       // options and files (name, size, sha256) that produced it
  std::string content_sha256;  // of the inputs that determine the calibration
  std::string device_id;       // the files' DeviceId header, when they had one
};

// Runs the core on the request. Errors (kInvalidInput) say why the data cannot be
// calibrated and name the file.
Result<ComputedCalibration> Compute(const CalibrationRequest& request);

}  // namespace imucal
