// The human-readable reports of the imucal commands.
#pragma once

#include <string>

#include "core/allan.h"
#include "core/multi_position.h"
#include "core/rate_table.h"
#include "core/run_to_run.h"
#include "core/six_position.h"
#include "core/thermal.h"

namespace imucal::cli {

std::string Report(const SixPositionCalibration& calibration);
std::string Report(const RunToRun& drift);
std::string Report(const RecordingAllan& allan);
std::string Report(const RateTableCalibration& calibration);
std::string Report(const MultiPositionCalibration& calibration);
std::string Report(const ThermalCalibration& calibration);

}  // namespace imucal::cli
