// Simulated poses and steps summarized as the service would, without the text
// round trip (that is the reader's test), and the coverage the estimator tests over
// many runs count.
#pragma once

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/position_summary.h"
#include "core/simulator.h"
#include "core/uncertainty.h"

namespace imucal::testing {

// A simulated table's channels summarized with `options`.
inline PositionSummary SummarizeTable(const XsensTable& table, const std::string& name,
                                      const SummaryOptions& options = {}) {
  Recording rec;
  rec.source = name;
  rec.update_rate_hz = table.update_rate_hz;
  for (const XsensColumn& col : table.columns) {
    for (int c = 0; c < kChannelCount; ++c) {
      if (col.name == kChannelNames[c]) rec.channels[c] = col.values;
    }
    if (col.name == "SampleTimeFine") {  // 10 kHz ticks, as the reader takes them
      for (double tick : col.values) rec.time_s.push_back(tick * 1e-4);
    }
  }
  Result<PositionSummary> s = SummarizePosition(rec, options);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : PositionSummary{};
}

inline PositionSummary SummarizePose(const SimulatedPose& pose, const std::string& name) {
  return SummarizeTable(pose.table, name);
}

// The share of errors within k = 2 standard uncertainties.
struct Coverage {
  int inside = 0, total = 0;
  void Add(double error, double standard_uncertainty) {
    inside += std::abs(error) <= kCoverageFactor * standard_uncertainty;
    ++total;
  }
  double fraction() const { return static_cast<double>(inside) / total; }
};

}  // namespace imucal::testing
