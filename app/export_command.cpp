// `qcd export CASE.yaml --target c --out DIR [--float|--double]` (issue 22):
// the case's controller as allocation-free C (codegen/), and test vectors:
// the inputs a closed-loop run of the case (and a 50 s helix) gave its
// controller, with the outputs of the library's controller configured as
// the export is (same period, same SOE horizon) on those inputs.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/yaml_reader.hpp"
#include "codegen/c_controller.hpp"
#include "core/closed_loop.hpp"
#include "core/rotors.hpp"

namespace qcd::app {

namespace {

struct ReplayInput {
  Vec12<double> x;
  double omega_bar;
  FlightReference<double> ref;
};

/// The controller's inputs at every control instant of a run of `c`; *result: how the run ended.
std::vector<ReplayInput> controller_inputs(const Case& c, SimResult* result) {
  std::vector<ReplayInput> out;
  const ClosedLoopSpec& spec = *c.closed_loop;
  const auto run = stream_closed_loop_case(c, [&](const ClosedLoopView<double>& v) {
    ReplayInput in;
    in.x = v.measured;
    in.omega_bar = net_rotor_speed(c.vehicle.layout, v.step.rotors.speeds);
    in.ref = to_flight_reference<double>(evaluate(spec.trajectory, v.step.t));
    out.push_back(in);
  });
  *result = run.result;
  return out;
}

/// A controller file (SPEC §14: a top-level `controller:` mapping and no
/// `vehicle:`) rather than a case.
bool is_controller_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception&) {
    return false;  // load_case reports it
  }
  return root.IsMap() && root["controller"] && root["controller"].IsMap() && !root["vehicle"];
}

/// A controller file's check flight: the law exactly as the file has it, on
/// its own nominal vehicle at its own period, flying trajectory 1 (a 1 m step
/// in x, y, z smoothed over 2 s) undisturbed for 15 s.
Case controller_file_case(const std::string& path) {
  const std::string text = "name: " + std::filesystem::path(path).stem().string() +
                           "\nvehicle: paper\nduration: 15.0\ncontroller: \"" +
                           std::filesystem::absolute(path).string() +
                           "\"\ntrajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 2, psi: 0}\n";
  Case c = parse_case(text, path, std::filesystem::path(path).parent_path().string());
  c.vehicle = c.closed_loop->controller.nominal;
  return c;
}

}  // namespace

int run_export(const std::string& case_path, const std::string& target, bool single, double horizon,
               const std::string& out_dir, bool allow_diverging) {
  if (target != "c") throw InputError("--target " + target + ": expected c (the only target)");
  Case c = is_controller_file(case_path) ? controller_file_case(case_path) : load_case(case_path);
  require_closed_loop(c, "to export");
  codegen::ExportOptions o;
  o.config = c.closed_loop->controller;
  o.dt = c.sim.dt_ctrl;
  o.precision = single ? codegen::Precision::single : codegen::Precision::double_precision;
  o.horizon_seconds = horizon;
  o.provenance = "from " + std::filesystem::path(case_path).filename().string() + " (" + c.name + ")";
  std::string why;
  if (!o.is_valid(&why)) throw InputError(case_path + ": cannot export its controller: " + why);

  // Test vectors: the case's run and a 50 s helix (SPEC 4), replayed through
  // the library controller with the export's operators.
  std::ostringstream vectors;
  vectors << "# qcd export test vectors: per step 12 measured states, omega_bar, reference (pos 3, vel 3, acc 3, psi, "
             "psi_dot, psi_ddot), the library's u (4), whether its tilt limit clipped (0/1); 'reset' starts a run\n";
  Case helix = c;
  helix.closed_loop->trajectory = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
  helix.sim.duration = 50.0;
  FractionalOptions f = o.config.fractional;
  f.horizon = codegen::export_horizon_steps(o);
  long steps = 0;
  std::string diverged;  // the check flights that diverged, named
  for (const Case* run : {&c, &helix}) {
    SimResult result;
    const std::vector<ReplayInput> inputs = controller_inputs(*run, &result);
    const std::string name = run == &c ? c.name + " (" + exact_text(c.sim.duration) + " s)" : "helix 50 s";
    const std::string ended =
        result.status == SimStatus::ok ? "ok" : "diverged at t = " + exact_text(result.diverged_at) + " s";
    std::fprintf(stderr, "export: %s: %zu controller steps (%s)\n", name.c_str(), inputs.size(), ended.c_str());
    if (result.status != SimStatus::ok) diverged += (diverged.empty() ? "" : ", ") + name + " " + ended;
    FlightController<double, FractionalOperatorWithRate<double>> library(
        o.config, o.dt, [&](const double& order) { return FractionalOperatorWithRate<double>(order, o.dt, f); });
    vectors << "reset\n";
    for (const ReplayInput& in : inputs) {
      const Vec4<double> u = library.command(in.ref, in.x, in.omega_bar);
      vectors << "step";
      for (int i = 0; i < 12; ++i) vectors << ' ' << exact_text(in.x(i));
      vectors << ' ' << exact_text(in.omega_bar);
      for (int i = 0; i < 3; ++i) vectors << ' ' << exact_text(in.ref.pos(i));
      for (int i = 0; i < 3; ++i) vectors << ' ' << exact_text(in.ref.vel(i));
      for (int i = 0; i < 3; ++i) vectors << ' ' << exact_text(in.ref.acc(i));
      vectors << ' ' << exact_text(in.ref.psi) << ' ' << exact_text(in.ref.psi_dot) << ' ' << exact_text(in.ref.psi_ddot);
      for (int i = 0; i < 4; ++i) vectors << ' ' << exact_text(u(i));
      vectors << ' ' << (library.tilt_limited() ? 1 : 0) << '\n';
      ++steps;
    }
  }

  if (!diverged.empty()) {
    if (!allow_diverging)
      throw InputError(case_path + ": refusing to export a controller whose check flight diverges (" + diverged +
                       " on " + plant_description(c.vehicle) + "); --allow-diverging exports it anyway, marked");
    o.warning = "this controller DIVERGED in its check flight (" + diverged + "); exported with --allow-diverging";
    std::fprintf(stderr, "export: WARNING: %s\n", o.warning.c_str());
  }
  const codegen::ExportSummary s = codegen::export_c(o);
  if (!s.ok) throw InputError(case_path + ": cannot export its controller: " + s.message);
  ensure_output_dir(out_dir);
  std::filesystem::create_directories(out_dir);
  for (const auto& file : s.files) write_file_atomic(out_dir + "/" + file.name, file.text);
  write_file_atomic(out_dir + "/qcd_vectors.txt", vectors.str());
  std::printf("exported %s (%s) for dt = %g s: %ld bytes of state, %ld bytes of constants, %d SOE operators with %d "
              "exponentials; %ld test-vector steps; files in %s\n",
              std::string(to_string(o.config.type)).c_str(), single ? "float" : "double", o.dt, s.state_bytes,
              s.constant_bytes, s.operators, s.exponentials, steps, out_dir.c_str());
  return kExitOk;
}

}  // namespace qcd::app
