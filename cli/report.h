// The human-readable report of `imucal calibrate` and `imucal drift`.
#pragma once

#include <string>

#include "core/run_to_run.h"
#include "core/six_position.h"

namespace imucal::cli {

std::string Report(const SixPositionCalibration& calibration);
std::string Report(const RunToRun& drift);

}  // namespace imucal::cli
