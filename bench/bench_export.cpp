// The exported flight code against the library controller (issue 22): host
// nanoseconds per control step of PFOID-SMC-BS (12 SOE operators) as
// FlightController<double> (the library), and as the generated C in double
// and in float, compiled with the host's cc -O2 and called through its C ABI
// (codegen::HostController), over the controller inputs of trajectory 1.
//   build/bench/bench_export
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "app/case_file.hpp"
#include "codegen/c_controller.hpp"
#include "codegen/host_controller.hpp"
#include "core/closed_loop.hpp"
#include "core/open_loop.hpp"

namespace {

using namespace qcd;

struct Inputs {
  std::vector<Vec12<double>> x;
  std::vector<double> omega;
  std::vector<FlightReference<double>> ref;
};

const app::Case& the_case() {
  static const app::Case c = app::load_case(std::string(QCD_SOURCE_DIR) + "/cases/paper/t1_pfoid_smc_bs_nominal_sen0p1.yaml");
  return c;
}

/// The controller inputs of a disturbance-free run of trajectory 1 (15 s).
const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs r;
    const app::Case& c = the_case();
    NoDisturbance<double> none;
    run_closed_loop(c.vehicle, c.closed_loop->controller,
                    [&](double t) { return to_flight_reference<double>(evaluate(c.closed_loop->trajectory, t)); }, none,
                    c.sim, c.initial_state, [&](const ClosedLoopView<double>& v) {
                      r.x.push_back(v.measured);
                      r.omega.push_back(net_rotor_speed(c.vehicle.layout, v.step.rotors.speeds));
                      r.ref.push_back(to_flight_reference<double>(evaluate(c.closed_loop->trajectory, v.step.t)));
                    });
    return r;
  }();
  return in;
}

std::string exported(bool single) {
  const std::string dir = (std::filesystem::temp_directory_path() / (single ? "qcd_bench_export_float" : "qcd_bench_export_double")).string();
  std::filesystem::create_directories(dir);
  codegen::ExportOptions o;
  o.config = the_case().closed_loop->controller;
  o.dt = the_case().sim.dt_ctrl;
  o.precision = single ? codegen::Precision::single : codegen::Precision::double_precision;
  for (const auto& f : codegen::export_c(o).files) std::ofstream(dir + "/" + f.name) << f.text;
  return dir;
}

void BM_LibraryController(benchmark::State& state) {
  const Inputs& in = inputs();
  const app::Case& c = the_case();
  FractionalOptions f = c.closed_loop->controller.fractional;
  codegen::ExportOptions defaults;  // the export's default horizon at the case's period
  defaults.dt = c.sim.dt_ctrl;
  f.horizon = codegen::export_horizon_steps(defaults);
  auto make = [&] {
    return std::make_unique<FlightController<double, FractionalOperatorWithRate<double>>>(
        c.closed_loop->controller, c.sim.dt_ctrl,
        [&](const double& order) { return FractionalOperatorWithRate<double>(order, c.sim.dt_ctrl, f); });
  };
  auto lib = make();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lib->command(in.ref[k], in.x[k], in.omega[k]));
    if (++k == in.x.size()) {
      k = 0;
      state.PauseTiming();
      lib = make();
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ExportedController(benchmark::State& state, bool single) {
  const Inputs& in = inputs();
  codegen::HostController c(exported(single), single);
  if (!c.ok()) {
    state.SkipWithError(c.error().c_str());
    return;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.step(in.x[k], in.omega[k], in.ref[k]));
    if (++k == in.x.size()) {
      k = 0;
      c.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_LibraryController);
BENCHMARK_CAPTURE(BM_ExportedController, c_double, false);
BENCHMARK_CAPTURE(BM_ExportedController, c_float, true);
