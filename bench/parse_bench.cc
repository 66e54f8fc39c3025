// Parsing speed of Xsens MT Manager exports (target: 400 MB/s on one core), and the
// rest of a pose's pipeline for comparison.
#include <benchmark/benchmark.h>

#include "core/position_summary.h"
#include "core/simulator.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"

namespace imucal {
namespace {

// One simulated 60 s, 100 Hz pose in the 17-column MT Manager layout (about 1 MB).
const std::string& ExportText(char delimiter) {
  static std::string text[2];
  std::string& t = text[delimiter == ' '];
  if (t.empty()) {
    SixPositionSimulation sim;
    const auto poses = SimulateSixPosition(RandomErrorModel(ImuGrade::kMems, 1), sim);
    t = WriteXsensText(poses[4].table, {delimiter, true});
  }
  return t;
}

void BM_ReadXsensText(benchmark::State& state) {
  const std::string& text = ExportText(state.range(0) ? ' ' : '\t');
  for (auto _ : state) {
    Result<Recording> r = ReadXsensText(text, "bench.txt", {});
    if (!r.ok()) state.SkipWithError(r.status().message().c_str());
    benchmark::DoNotOptimize(r);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
  state.SetLabel(state.range(0) ? "space-delimited" : "tab-delimited");
}
BENCHMARK(BM_ReadXsensText)->Arg(0)->Arg(1);

void BM_SummarizePosition(benchmark::State& state) {
  Result<Recording> r = ReadXsensText(ExportText('\t'), "bench.txt", {});
  for (auto _ : state) {
    Result<PositionSummary> s = SummarizePosition(*r, {});
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * r->size()));
}
BENCHMARK(BM_SummarizePosition);

}  // namespace
}  // namespace imucal

BENCHMARK_MAIN();
