// Dynamics evaluation and RK4 steps in double (issue 2 target: >= 3e6 RK4 steps/s on one core).
#include <benchmark/benchmark.h>

#include "core/integrate.hpp"
#include "core/open_loop.hpp"
#include "core/plant.hpp"
#include "core/simulate.hpp"

namespace {

qcd::Vec12<double> moving_state() {
  qcd::Vec12<double> x;
  x << 0.1, 0.2, -0.1, 0.3, 0.05, -0.2, 1.0, 0.1, 0.5, 0.2, -0.3, 0.1;
  return x;
}

void BM_EulerDerivative(benchmark::State& state) {
  const qcd::QuadParams p = qcd::paper_params();
  qcd::Vec12<double> x = moving_state();
  const qcd::Vec4<double> u(11.0, 0.01, -0.02, 0.001);
  const qcd::Vec6<double> d = qcd::Vec6<double>::Zero();
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    auto dx = qcd::euler_derivative(p, x, u, 30.0, d);
    benchmark::DoNotOptimize(dx);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EulerDerivative);

void BM_PlantRk4Step(benchmark::State& state) {
  const qcd::QuadParams p = qcd::paper_params();
  qcd::PlantVec<double> s;
  s.head<12>() = moving_state();
  s.tail<4>().setConstant(2.744);
  const qcd::Vec4<double> set_point(2.8, 2.7, 2.75, 2.74);
  const qcd::Vec6<double> d = qcd::Vec6<double>::Zero();
  const qcd::ActuatorHold<double> held = qcd::hold_actuator(p.actuator, set_point);
  const auto f = [&](double, const qcd::PlantVec<double>& y) { return qcd::plant_derivative(p, y, held, d); };
  for (auto _ : state) {
    s = qcd::rk4_step(f, 0.0, s, 1e-6);  // tiny step: the state stays in range for any iteration count
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantRk4Step);

void BM_OpenLoopSimulation10s(benchmark::State& state) {
  const qcd::QuadParams p = qcd::paper_params();
  qcd::SimOptions opt;
  opt.duration = 10.0;
  for (auto _ : state) {
    qcd::OpenLoopInputs<double> inputs(qcd::Vec4<double>(p.m * p.g, 0, 0, 0));
    qcd::NoDisturbance<double> none;
    long rows = 0;
    auto r = qcd::simulate(p, opt, qcd::Vec12<double>::Zero().eval(), inputs, none,
                           [&](const qcd::StepView<double>&) { ++rows; });
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * opt.steps());
}
BENCHMARK(BM_OpenLoopSimulation10s)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// The seed's 12-state model alone, inputs and Ω̄ held (no actuator states).
void BM_EulerRk4Step(benchmark::State& state) {
  const qcd::QuadParams p = qcd::paper_params();
  qcd::Vec12<double> x = moving_state();
  const qcd::Vec4<double> u(11.0, 0.01, -0.02, 0.001);
  const qcd::Vec6<double> d = qcd::Vec6<double>::Zero();
  const auto f = [&](double, const qcd::Vec12<double>& y) { return qcd::euler_derivative(p, y, u, 30.0, d); };
  for (auto _ : state) {
    x = qcd::rk4_step(f, 0.0, x, 1e-6);
    benchmark::DoNotOptimize(x);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EulerRk4Step);

}  // namespace
