// Issue 8 benchmark: the demo certification (cases/certify/paper_mass20.yaml:
// 6 channels, a 3-parameter box m ±20 %, s_en ∈ [0.1, 1], A_sn ∈ [0, 1],
// width limit 1/32). BM_CertifyPaperMass20Paving: the paving alone (certify());
// BM_CertifyPaperMass20Command: what scripts/demo runs, `qcd certify CASE
// --out DIR` (paving, nominal brackets, margins, falsification simulations,
// report with gnuplot SVGs). Counters: leaves, boxes examined, d⁺ brackets,
// sub-searches, branch-and-bound boxes, volume fraction per label and form.
// Target ≤ 20 s on 2 cores.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "app/certify_case.hpp"
#include "app/commands.hpp"
#include "verify/certify.hpp"

namespace {

const std::string kCase = std::string(QCD_SOURCE_DIR) + "/cases/certify/paper_mass20.yaml";

void counters(benchmark::State& state, const qcd::verify::Certificate& c) {
  state.counters["leaves"] = double(c.boxes.size());
  state.counters["boxes_examined"] = double(c.boxes_examined);
  state.counters["dplus_brackets"] = double(c.bound_calls);
  state.counters["sub_searches"] = double(c.bound_entries);
  state.counters["bnb_boxes"] = double(c.bound_boxes);
  state.counters["vol_holds"] = c.volume[2][0];
  state.counters["vol_violated"] = c.volume[2][1];
  state.counters["vol_undecided"] = c.volume[2][2];
  state.counters["vol_unresolved"] = c.volume_unresolved;
  state.counters["seed_holds"] = c.volume[0][0];
  state.counters["seed_violated"] = c.volume[0][1];
  state.counters["energy_holds"] = c.volume[1][0];
  state.counters["energy_violated"] = c.volume[1][1];
  state.counters["energy_undecided"] = c.volume[1][2];
}

void BM_CertifyPaperMass20Paving(benchmark::State& state) {
  const qcd::app::CertifyCase cc = qcd::app::load_certify_case(kCase);
  qcd::verify::Certificate c;
  for (auto _ : state) {
    c = qcd::verify::certify(cc.options);
    benchmark::DoNotOptimize(c.verdict);
  }
  counters(state, c);
}
BENCHMARK(BM_CertifyPaperMass20Paving)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_CertifyPaperMass20Command(benchmark::State& state) {
  const std::string out = (std::filesystem::temp_directory_path() / "qcd_bench_certify").string();
  for (auto _ : state) {
    // run_certify prints its summary on stdout; keep the benchmark table readable.
    std::fflush(stdout);
    const int rc = qcd::app::run_certify(kCase, out);
    if (rc != 0) state.SkipWithError("qcd certify failed");
  }
  counters(state, qcd::verify::certify(qcd::app::load_certify_case(kCase).options));
}
BENCHMARK(BM_CertifyPaperMass20Command)->Unit(benchmark::kSecond)->Iterations(3)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
