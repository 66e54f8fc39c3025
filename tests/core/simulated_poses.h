// Simulated poses summarized as the service would, without the text round trip
// (that is the reader's test): for the estimator tests over many runs.
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "core/position_summary.h"
#include "core/simulator.h"

namespace imucal::testing {

inline PositionSummary SummarizePose(const SimulatedPose& pose, const std::string& name) {
  Recording rec;
  rec.source = name;
  for (const XsensColumn& col : pose.table.columns) {
    for (int c = 0; c < kChannelCount; ++c) {
      if (col.name == kChannelNames[c]) rec.channels[c] = col.values;
    }
  }
  Result<PositionSummary> s = SummarizePosition(rec, {});
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : PositionSummary{};
}

}  // namespace imucal::testing
