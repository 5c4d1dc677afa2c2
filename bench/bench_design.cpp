// The certified design loop (issue 17): wall time of whole `qcd design` runs
// and their rounds, on the test's small case and on the demo boxes.
//
//   build/bench/bench_design [--benchmark_filter=…]
//
// Each benchmark runs the loop once (Iterations(1)); counters: rounds,
// achieved (1/0), per-round seconds round<i>_s, and the certified fraction
// and counterexamples of the last round.
#include <benchmark/benchmark.h>

#include <string>

#include "app/design_case.hpp"

namespace {

void run(benchmark::State& state, const std::string& relative) {
  const qcd::app::DesignCase dc = qcd::app::load_design_case(std::string(QCD_SOURCE_DIR) + "/" + relative);
  qcd::loop::DesignLoopSummary s;
  for (auto _ : state) s = qcd::loop::design_loop(dc.options);
  state.counters["rounds"] = double(s.rounds.size());
  state.counters["achieved"] = s.achieved ? 1.0 : 0.0;
  for (const auto& r : s.rounds) state.counters["round" + std::to_string(r.index) + "_s"] = r.seconds;
  if (!s.rounds.empty()) {
    state.counters["certified_fraction"] = s.rounds.back().certified_fraction;
    state.counters["counterexamples"] = double(s.rounds.back().counterexamples.size());
  }
  state.counters["seconds"] = s.seconds;
}

void BM_SmallCase(benchmark::State& state) { run(state, "tests/loop/cases/design_small.yaml"); }
void BM_PaperRobust(benchmark::State& state) { run(state, "cases/design/paper_robust.yaml"); }
void BM_PaperRobustShort(benchmark::State& state) { run(state, "cases/design/paper_robust_short.yaml"); }

}  // namespace

BENCHMARK(BM_SmallCase)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_PaperRobust)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_PaperRobustShort)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
