// Closed-loop runs (issue 4 targets): one 50-s helix with PFOID-SMC-BS (six
// channels, SOE operators, dt_ctrl = 1e-3, RK4) ≤ 50 ms on one core; 1000
// trajectory-1 runs with random plant mass in ±20 % ≤ 30 s on 2 threads (one
// run per task). The same with full-memory GL shows what SOE buys.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "core/open_loop.hpp"
#include "core/simulate.hpp"
#include "core/trajectories.hpp"

namespace {

using namespace qcd;

// The seed's disturbances with the gust (helix: from 25 s). s_en = 0.1: at the
// printed s_en = 1 the runs fly away (dx = 18 m/s² > g·tan 35°) and since
// issue 15 stop as `diverged` at the 50 m limit, which would time a shorter run.
DisturbanceOptions seed_disturbances(double gust_start, double external_scale = 0.1) {
  DisturbanceOptions d;
  d.external_scale = external_scale;
  d.gust.enabled = true;
  d.gust.start = gust_start;
  return d;
}

SimResult run_one(const QuadParams& plant, const ControllerConfig<double>& cfg, const ReferenceTrajectory& traj,
                  double duration, double gust_start, double* sink, double external_scale = 0.1) {
  SimOptions opt;
  opt.duration = duration;
  DisturbanceModel<double> dist(seed_disturbances(gust_start, external_scale), plant);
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
    if (r.status != SimStatus::ok) state.SkipWithError("the helix diverged: the timing would be of a shorter run");
    benchmark::DoNotOptimize(r.steps);
  }
  benchmark::DoNotOptimize(sink);
  state.SetLabel(state.range(0) == 0 ? "soe" : "gl_full_memory");
}
BENCHMARK(BM_HelixPfoid)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_HelixPfoid)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

// The bare loop (issue 15's baseline): the same plant, RK4 integration,
// disturbance model and helix reference through simulate(), with a plain PD
// position law (small-angle tilt from the desired accelerations) and a PD
// attitude law; no fractional operators, no command filter, no telemetry.
struct BarePd {
  QuadParams p;
  ReferenceTrajectory traj;
  Vec4<double> command(double t, const Vec12<double>& x, double /*omega_bar*/) const {
    const Reference r = evaluate(traj, t);
    last_pos = r.pos;
    const Vec3<double> pos(x(kX), x(kY), x(kZ)), vel(x(kXDot), x(kYDot), x(kZDot));
    const Vec3<double> a = r.acc + 2.0 * (r.vel - vel) + 1.5 * (r.pos - pos);
    const double theta_d = std::clamp(a.x() / p.g, -0.6, 0.6), phi_d = std::clamp(-a.y() / p.g, -0.6, 0.6);
    const double uz = p.m * (a.z() + p.g) / std::max(std::cos(x(kPhi)) * std::cos(x(kTheta)), 0.3);
    const double kp = 60.0, kd = 14.0;
    const double u_phi = p.Jxx / p.l * (kp * (phi_d - x(kPhi)) - kd * x(kPhiDot));
    const double u_theta = p.Jyy / p.l * (kp * (theta_d - x(kTheta)) - kd * x(kThetaDot));
    const double u_psi = p.Jzz * (kp * (r.psi - x(kPsi)) - kd * x(kPsiDot));
    return Vec4<double>(uz, u_phi, u_theta, u_psi);
  }
  Vec3<double> reference_position() const { return last_pos; }
  mutable Vec3<double> last_pos = Vec3<double>::Zero();
};

SimResult run_bare(const QuadParams& plant, const ReferenceTrajectory& traj, double duration, double gust_start,
                   double external_scale) {
  SimOptions opt;
  opt.duration = duration;
  DisturbanceModel<double> dist(seed_disturbances(gust_start, external_scale), plant);
  BarePd ctrl{plant, traj};
  return simulate(plant, opt, Vec12<double>::Zero().eval(), ctrl, dist, [](const StepView<double>&) {});
}

// The same bare loop without any disturbance model (only the plant, RK4 and the PD law).
SimResult run_bare_undisturbed(const QuadParams& plant, const ReferenceTrajectory& traj, double duration) {
  SimOptions opt;
  opt.duration = duration;
  NoDisturbance<double> none;
  BarePd ctrl{plant, traj};
  return simulate(plant, opt, Vec12<double>::Zero().eval(), ctrl, none, [](const StepView<double>&) {});
}

void BM_HelixBareLoop(benchmark::State& state) {
  const ReferenceTrajectory helix = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
  for (auto _ : state) {
    const SimResult r = run_bare(paper_params(), helix, 50.0, 25.0, 0.1);
    if (r.status != SimStatus::ok) state.SkipWithError("the bare loop diverged");
    benchmark::DoNotOptimize(r.steps);
  }
}
BENCHMARK(BM_HelixBareLoop)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_HelixBareLoopUndisturbed(benchmark::State& state) {
  const ReferenceTrajectory helix = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
  for (auto _ : state) {
    const SimResult r = run_bare_undisturbed(paper_params(), helix, 50.0);
    if (r.status != SimStatus::ok) state.SkipWithError("the bare loop diverged");
    benchmark::DoNotOptimize(r.steps);
  }
}
BENCHMARK(BM_HelixBareLoopUndisturbed)->Unit(benchmark::kMillisecond)->Iterations(5);

// Both in one benchmark run, alternating, so the ratio sees the same machine
// state: counters bare_ms, pfoid_ms and ratio (medians of 5 pairs). Both at
// s_en = 0.1 so that both fly the whole 50 s (checked).
void BM_HelixPfoidOverBare(benchmark::State& state) {
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  const ReferenceTrajectory helix = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
  std::vector<double> bare, undisturbed, pfoid;
  double sink = 0.0;
  const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  for (auto _ : state) {
    for (int k = 0; k < 5; ++k) {
      auto t0 = std::chrono::steady_clock::now();
      const SimResult rb = run_bare(paper_params(), helix, 50.0, 25.0, 0.1);
      auto t1 = std::chrono::steady_clock::now();
      const SimResult ru = run_bare_undisturbed(paper_params(), helix, 50.0);
      auto t2 = std::chrono::steady_clock::now();
      const SimResult rf = run_one(paper_params(), cfg, helix, 50.0, 25.0, &sink, 0.1);
      auto t3 = std::chrono::steady_clock::now();
      if (rb.status != SimStatus::ok || ru.status != SimStatus::ok || rf.status != SimStatus::ok)
        state.SkipWithError("a run diverged");
      bare.push_back(ms(t0, t1));
      undisturbed.push_back(ms(t1, t2));
      pfoid.push_back(ms(t2, t3));
    }
  }
  benchmark::DoNotOptimize(sink);
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double b = median(bare), u = median(undisturbed), f = median(pfoid);
  state.counters["bare_ms"] = b;
  state.counters["bare_undisturbed_ms"] = u;
  state.counters["pfoid_ms"] = f;
  state.counters["ratio"] = f / b;
  state.counters["ratio_undisturbed"] = f / u;
}
BENCHMARK(BM_HelixPfoidOverBare)->Unit(benchmark::kMillisecond)->Iterations(1);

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
