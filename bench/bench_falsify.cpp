// Falsification (issue 16): on the demo case, simulations and seconds to the
// first counterexample and to the final worst robustness of the gradient
// search, against Sobol-only sampling with the same simulation budget.
//
//   build/bench/bench_falsify [--benchmark_filter=…]
//
// Each benchmark runs one search (Iterations(1)) and reports, per
// requirement, counters <requirement>.<counter>:
//   first_cex_sims / first_cex_s   the first counterexample (simulation, seconds)
//   worst                          the final worst robustness (−1e300 for −∞)
//   sims_to_worst                  the simulation at which the final worst was reached
//   sims                           simulations used (Jet passes counted as one each)
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <string>

#include "app/falsify_case.hpp"
#include "verify/falsify.hpp"

namespace {

using qcd::verify::FalsifyOptions;
using qcd::verify::FalsifySummary;

FalsifyOptions demo_case() {
  return qcd::app::load_falsify_case(std::string(QCD_SOURCE_DIR) + "/cases/falsify/paper_pfoid.yaml").options;
}

/// The demo with the motor lag fixed at 0 (the seed's plant): every run
/// finishes, so the robustness stays finite and the descents have work.
FalsifyOptions finite_case() {
  FalsifyOptions o = demo_case();
  for (auto& d : o.space)
    if (d.kind == qcd::verify::SearchDimension::Kind::parameter && d.param == qcd::Param::T_m) d.upper = 0.0;
  return o;
}

FalsifyOptions sobol_only(FalsifyOptions o) {
  o.screen = int(o.max_simulations) - 1;  // the centre and the rest Sobol points
  o.starts = 0;
  return o;
}

void report(benchmark::State& state, const FalsifySummary& s) {
  for (const auto& q : s.requirements) {
    state.counters[q.name + ".first_cex_sims"] = double(q.first_counterexample_simulation);
    state.counters[q.name + ".first_cex_s"] = q.first_counterexample_seconds;
    state.counters[q.name + ".worst"] = std::isfinite(q.worst) ? q.worst : -1e300;
    state.counters[q.name + ".sims_to_worst"] = s.points.empty() ? 0.0 : double(s.points[q.point].simulation);
  }
  state.counters["sims"] = double(s.simulations);
  state.counters["jet_sims"] = double(s.jet_simulations);
  state.counters["seconds"] = s.seconds;
}

void run(benchmark::State& state, const FalsifyOptions& o) {
  FalsifySummary s;
  for (auto _ : state) s = qcd::verify::falsify(o);
  report(state, s);
}

void BM_DemoGradient(benchmark::State& state) { run(state, demo_case()); }
void BM_DemoSobolOnly(benchmark::State& state) { run(state, sobol_only(demo_case())); }
void BM_FiniteGradient(benchmark::State& state) { run(state, finite_case()); }
void BM_FiniteSobolOnly(benchmark::State& state) { run(state, sobol_only(finite_case())); }

}  // namespace

BENCHMARK(BM_DemoGradient)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DemoSobolOnly)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_FiniteGradient)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_FiniteSobolOnly)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
