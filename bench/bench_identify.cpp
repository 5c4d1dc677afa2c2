// Identification on the real Crazyflie log (issue 6): wall time, iterations
// and linear solver for 5, 15, 30 s of the 1 kHz log, and the longest span
// the repository's window holds (31.5-66 s, 34.5 s: the 60 s point of the
// issue is not available in the kept window; the full log has 37.7 s of flight).
//   build-*/bench/bench_identify   (one identification per length; CPU = whole process, both Ceres threads)
#include <benchmark/benchmark.h>

#include "app/identify_case.hpp"
#include "design/identify.hpp"

namespace {

const qcd::app::IdentifyCase& the_case() {
  static const qcd::app::IdentifyCase c =
      qcd::app::load_identify_case(std::string(QCD_SOURCE_DIR) + "/cases/identify/crazyflie_log10.yaml");
  return c;
}
const qcd::design::FlightLog& the_log() {
  static const qcd::design::FlightLog log =
      qcd::app::read_flight_log(std::string(QCD_SOURCE_DIR) + "/data/crazyflie/log10_30_66.csv", the_case().columns);
  return log;
}

/// What every identification benchmark reports of its last run.
void report(benchmark::State& state, const qcd::design::IdentificationSummary& s, const qcd::design::IdentificationOptions& o) {
  state.counters["segments"] = double(s.segments.size());
  state.counters["iterations"] = s.iterations;
  state.counters["solver_s"] = s.solver_seconds;
  state.counters["jacobian_s"] = s.jacobian_seconds;
  state.counters["covariance_s"] = s.covariance_seconds;
  state.counters["converged"] = s.converged;
  state.counters["free"] = double(o.free.size());
  state.SetLabel(s.linear_solver);
}

void BM_Identify(benchmark::State& state, double t0, double t1) {
  qcd::design::IdentificationOptions o = the_case().options;
  o.windows = {{t0, t1}};
  qcd::design::IdentificationSummary s;
  for (auto _ : state) {
    s = qcd::design::identify(the_log(), o);
    benchmark::DoNotOptimize(s.final_cost);
  }
  report(state, s, o);
  state.counters["log_s"] = t1 - t0;
  state.counters["samples"] = double(s.t.size());
  state.counters["first_stage_it"] = s.first_stage_iterations;
}

/// The joint Crazyflie case (issue 18): log10 35-60 s and log15 55-85 s
/// (270 segments, 15 free), with and without its 1000-replicate bootstrap.
void BM_IdentifyJoint(benchmark::State& state, bool bootstrap) {
  const auto c = qcd::app::load_identify_case(std::string(QCD_SOURCE_DIR) + "/cases/identify/crazyflie_joint.yaml");
  std::vector<qcd::design::LogInput> logs;
  for (const auto& l : c.logs) logs.push_back({l.name, qcd::app::read_flight_log(l.file, c.columns), l.windows});
  qcd::design::IdentificationOptions o = c.options;
  if (!bootstrap) o.bootstrap_replicates = 0;
  qcd::design::IdentificationSummary s;
  for (auto _ : state) {
    s = qcd::design::identify(logs, o);
    benchmark::DoNotOptimize(s.final_cost);
  }
  report(state, s, o);
  state.counters["bootstrap_s"] = s.bootstrap_seconds;
}

}  // namespace

BENCHMARK_CAPTURE(BM_IdentifyJoint, log10_25s_log15_30s, false)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_IdentifyJoint, log10_25s_log15_30s_bootstrap1000, true)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Identify, log_5s, 35.0, 40.0)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Identify, log_15s, 35.0, 50.0)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Identify, log_30s, 35.0, 65.0)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_Identify, log_34_5s_all_kept, 31.5, 66.0)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime()->UseRealTime();
