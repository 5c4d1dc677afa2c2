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
//   reach_sobol1x / reach_sobol10x the simulation at which the gradient search
//                                  first reached the final best of Sobol-only
//                                  sampling with its budget / ten times it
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

/// The finite case with the phases of the periodic terms searched too: four
/// dimensions (m, s_en, φ_ext, φ_ae), all differentiable.
FalsifyOptions phases_case() {
  FalsifyOptions o = finite_case();
  for (qcd::Param p : {qcd::Param::ext_phase, qcd::Param::aero_phase}) {
    qcd::verify::SearchDimension d;
    d.param = p;
    d.lower = 0.0;
    d.upper = 2.0 * M_PI;
    o.space.push_back(d);
  }
  return o;
}

FalsifyOptions sobol_only(FalsifyOptions o, long budget) {
  o.max_simulations = budget;
  o.screen = int(budget) - 1;  // the centre and the rest Sobol points
  o.starts = 0;
  return o;
}

/// The first simulation of the search at which requirement r's running worst
/// was at or below `target` (0: never).
long reached(const FalsifySummary& s, std::size_t r, double target) {
  for (const auto& p : s.points)
    if (r < p.robustness.size() && p.robustness[r] <= target) return p.simulation;
  return 0;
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

/// The gradient search against Sobol-only sampling with the same budget
/// (the gradient search's cap, 200) and with ten times it: per requirement,
/// the simulation at which the gradient search first reached each Sobol
/// search's final best (`reach_sobolN`, 0: never) and those bests.
void compare(benchmark::State& state, const FalsifyOptions& o) {
  FalsifySummary g, s1, s10;
  for (auto _ : state) {
    g = qcd::verify::falsify(o);
    s1 = qcd::verify::falsify(sobol_only(o, o.max_simulations));
    s10 = qcd::verify::falsify(sobol_only(o, 10 * o.max_simulations));
  }
  report(state, g);
  for (std::size_t r = 0; r < g.requirements.size(); ++r) {
    const std::string& n = g.requirements[r].name;
    state.counters[n + ".sobol1x_worst"] = s1.requirements[r].worst;
    state.counters[n + ".sobol1x_at"] = double(s1.points[s1.requirements[r].point].simulation);
    state.counters[n + ".reach_sobol1x"] = double(reached(g, r, s1.requirements[r].worst));
    state.counters[n + ".sobol10x_worst"] = s10.requirements[r].worst;
    state.counters[n + ".sobol10x_at"] = double(s10.points[s10.requirements[r].point].simulation);
    state.counters[n + ".reach_sobol10x"] = double(reached(g, r, s10.requirements[r].worst));
  }
  state.counters["sobol10x_seconds"] = s10.seconds;
}

void BM_DemoGradient(benchmark::State& state) { run(state, demo_case()); }
void BM_DemoSobolOnly(benchmark::State& state) { run(state, sobol_only(demo_case(), demo_case().max_simulations)); }
void BM_FiniteCompare(benchmark::State& state) { compare(state, finite_case()); }
void BM_PhasesCompare(benchmark::State& state) { compare(state, phases_case()); }

}  // namespace

BENCHMARK(BM_DemoGradient)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DemoSobolOnly)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_FiniteCompare)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_PhasesCompare)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
