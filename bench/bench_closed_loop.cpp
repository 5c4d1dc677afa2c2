// Closed-loop runs (issue 4 targets): one 50-s helix with PFOID-SMC-BS (six
// channels, SOE operators, dt_ctrl = 1e-3, RK4) ≤ 50 ms on one core; 1000
// trajectory-1 runs with random plant mass in ±20 % ≤ 30 s on 2 threads (one
// run per task). The same with full-memory GL shows what SOE buys.
#include <benchmark/benchmark.h>

#include <atomic>
#include <random>
#include <thread>
#include <vector>

#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "core/trajectories.hpp"

namespace {

using namespace qcd;

// The seed's disturbances (s_en = 1) with the helix's gust from 25 s.
DisturbanceOptions seed_disturbances(double gust_start) {
  DisturbanceOptions d;
  d.gust.enabled = true;
  d.gust.start = gust_start;
  return d;
}

SimResult run_one(const QuadParams& plant, const ControllerConfig<double>& cfg, const ReferenceTrajectory& traj,
                  double duration, double gust_start, double* sink) {
  SimOptions opt;
  opt.duration = duration;
  DisturbanceModel<double> dist(seed_disturbances(gust_start), plant);
  double acc = 0.0;
  const auto reference = [&](double t) { return to_flight_reference(evaluate(traj, t)); };
  const Vec12<double> x0 = Vec12<double>::Zero();
  const SimResult r = run_closed_loop(plant, cfg, reference, dist, opt, x0,
                                      [&](const ClosedLoopView<double>& v) { acc += v.channels[kChX].err; });
  *sink += acc;
  return r;
}

void BM_HelixPfoid(benchmark::State& state) {
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  cfg.fractional.method = state.range(0) == 0 ? FractionalMethod::soe : FractionalMethod::gl;
  const ReferenceTrajectory helix = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
  double sink = 0.0;
  for (auto _ : state) {
    const SimResult r = run_one(paper_params(), cfg, helix, 50.0, 25.0, &sink);
    benchmark::DoNotOptimize(r.steps);
  }
  benchmark::DoNotOptimize(sink);
  state.SetLabel(state.range(0) == 0 ? "soe" : "gl_full_memory");
}
BENCHMARK(BM_HelixPfoid)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_HelixPfoid)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

// Batch of trajectory-1 runs (15 s, seed disturbances, gust at 8 s) with the
// plant mass drawn uniformly in ±20 % (seeded), on std::threads.
void BM_MassBatch(benchmark::State& state) {
  const int runs = int(state.range(0)), threads = int(state.range(1));
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  cfg.fractional.method = state.range(2) == 0 ? FractionalMethod::soe : FractionalMethod::gl;
  const ReferenceTrajectory step = StepTrajectory(Vec3<double>::Zero(), Vec3<double>(1, 1, 1), 0.0, 0.0);
  std::vector<double> masses(static_cast<std::size_t>(runs));
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.8, 1.2);
  for (auto& m : masses) m = 1.12 * u(rng);
  int diverged = 0;
  for (auto _ : state) {
    std::atomic<int> next{0}, bad{0};
    std::vector<std::thread> pool;
    for (int k = 0; k < threads; ++k)
      pool.emplace_back([&] {
        double sink = 0.0;
        for (int i; (i = next.fetch_add(1)) < runs;) {
          QuadParams plant = paper_params();
          plant.m = masses[std::size_t(i)];
          if (run_one(plant, cfg, step, 15.0, 8.0, &sink).status != SimStatus::ok) bad.fetch_add(1);
        }
        benchmark::DoNotOptimize(sink);
      });
    for (auto& t : pool) t.join();
    diverged = bad.load();
  }
  state.counters["runs"] = runs;
  state.counters["diverged"] = diverged;
  state.SetLabel(state.range(2) == 0 ? "soe" : "gl_full_memory");
}
BENCHMARK(BM_MassBatch)->Args({1000, 2, 0})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_MassBatch)->Args({20, 2, 1})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
