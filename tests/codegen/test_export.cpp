// `qcd export` (issue 22): the generated C compiles as strict C99 with every
// warning an error, and replaying the inputs of library runs (15 s of
// trajectory 1, 50 s of the helix) it reproduces the library controller's
// commands — to 1e-9 relative in double at every step whose switching
// argument is not within 1e-9 of zero; in float to a tolerance derived from
// float's precision. Bad input exits 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/controller_file.hpp"
#include "app/requirements_case.hpp"
#include "codegen/c_controller.hpp"
#include "codegen/host_controller.hpp"
#include "core/closed_loop.hpp"
#include "core/metrics.hpp"
#include "core/open_loop.hpp"
#include "core/rotors.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd {
namespace {

namespace fs = std::filesystem;
using testing::CommandRun;
using testing::run_qcd;
using testing::run_shell;

const std::string kCases = std::string(QCD_SOURCE_DIR) + "/cases/paper/";

struct Replay {
  long runs = -1, steps = -1, mismatches = -1, near_switch = -1, after_clip = -1;
  double max_error = -1.0;
  int status = -1;
  std::string output;
};

/// Exports `case_file`, compiles the C with the host compiler as strict C99, replays the vectors.
Replay export_and_replay(const std::string& case_file, const std::string& dir, const std::string& flags, double tol,
                         double band, double floor_fraction) {
  Replay r;
  const CommandRun e = run_qcd("export " + case_file + " --target c --out " + dir + " " + flags);
  r.output = e.output;
  if (e.status != 0) return r;
  const CommandRun cc = run_shell(std::string(QCD_HOST_CC) + " -std=c99 -Wall -Wextra -Werror -pedantic -O2 -o " + dir +
                                  "/replay " + dir + "/qcd_controller.c " + dir + "/qcd_replay.c -lm");
  r.output += cc.output;
  if (cc.status != 0) return r;
  char t[96];
  std::snprintf(t, sizeof t, "%.3g %.3g %.3g", tol, band, floor_fraction);
  const CommandRun run = run_shell(dir + "/replay " + dir + "/qcd_vectors.txt " + t);
  r.output += run.output;
  r.status = run.status;
  const std::size_t at = run.output.find("runs ");
  if (at != std::string::npos)
    std::sscanf(run.output.c_str() + at, "runs %ld steps %ld max_relative_error %lf mismatches %ld near_switch %ld after_clip %ld",
                &r.runs, &r.steps, &r.max_error, &r.mismatches, &r.near_switch, &r.after_clip);
  return r;
}

/// Double: relative error against |u| (floor 1e-3 of the run's peak), switching band 1e-9, and the
/// tilt decisions must never part. Float: see kFloatTolerance.
void expect_replays(const std::string& case_name, bool single, double tol, double band, double floor_fraction) {
  const std::string dir = testing::fresh_dir("export/" + case_name + (single ? "_float" : ""));
  const Replay r = export_and_replay(kCases + case_name + ".yaml", dir, single ? "--float" : "", tol, band, floor_fraction);
  std::printf("%s %s: %ld runs, %ld steps, max error %.3e, %ld steps apart near a switch, %ld after the tilt "
              "decisions parted\n",
              case_name.c_str(), single ? "float" : "double", r.runs, r.steps, r.max_error, r.near_switch, r.after_clip);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.runs, 2);
  EXPECT_EQ(r.steps, 15001 + 50001) << "15 s of trajectory 1 and 50 s of the helix at 1 ms";
  EXPECT_EQ(r.mismatches, 0);
  EXPECT_LT(r.near_switch, r.steps / 1000) << "switch-adjacent steps must be rare";
  EXPECT_LE(r.max_error, tol);
  if (!single) {
    EXPECT_EQ(r.after_clip, 0) << "in double the tilt limit must decide as the library's";
  } else {
    EXPECT_GT(r.steps - r.after_clip, 15000) << "too few steps compared";
  }
}

TEST(Export, PfoidSmcBsInDoubleReplaysTheLibraryToOneBillionth) {
  expect_replays("t1_pfoid_smc_bs_nominal_sen0p1", false, 1e-9, 1e-9, 1e-3);
}
TEST(Export, PidSmcInDoubleReplaysTheLibraryToOneBillionth) { expect_replays("t1_pid_smc_nominal_sen0p1", false, 1e-9, 1e-9, 1e-3); }
TEST(Export, SmcBsInDoubleReplaysTheLibraryToOneBillionth) { expect_replays("t1_smc_bs_nominal_sen0p1", false, 1e-9, 1e-9, 1e-3); }

// Float: unit roundoff u_f = 2^-24 = 6.0e-8. The fractional rates are
// backward differences over h = 1 ms of operator values up to |v| ≈ 10, so a
// rate carries an absolute error up to ≈ 2·u_f·|v|/h = 1.2e-3, and enters the
// switching argument and the command through gains up to ≈ 10: arguments
// within 1e-2 of zero may take the other sign (counted apart), and commands
// may differ by ≈ 1e-2 of the channel's peak command — the tolerance, as a
// fraction of that peak. A run is compared until the float controller's tilt
// limit first decides differently from the library's (the x/y integrals are
// then fed differently for good); the closed-loop tests below are the check
// past that point.
constexpr double kFloatTolerance = 1e-2, kFloatBand = 1e-2;
TEST(Export, PfoidSmcBsInFloatReplaysTheLibraryToFloatsPrecision) {
  expect_replays("t1_pfoid_smc_bs_nominal_sen0p1", true, kFloatTolerance, kFloatBand, 1.0);
}
TEST(Export, PidSmcInFloatReplaysTheLibraryToFloatsPrecision) {
  expect_replays("t1_pid_smc_nominal_sen0p1", true, kFloatTolerance, kFloatBand, 1.0);
}
TEST(Export, SmcBsInFloatReplaysTheLibraryToFloatsPrecision) {
  expect_replays("t1_smc_bs_nominal_sen0p1", true, kFloatTolerance, kFloatBand, 1.0);
}

TEST(Export, CrazyflieAdapterCompilesAgainstTheFirmwaresStructFields) {
  const std::string dir = testing::fresh_dir("export/crazyflie");
  const CommandRun e = run_qcd("export " + kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml --target c --float --out " + dir);
  ASSERT_EQ(e.status, 0) << e.output;
  // The firmware builds with gnu11 (its structs use anonymous unions).
  const CommandRun cc = run_shell(std::string(QCD_HOST_CC) + " -std=gnu11 -Wall -Wextra -Werror -O2 -c -I" + dir + " -I" +
                                  std::string(QCD_SOURCE_DIR) + "/tests/codegen/crazyflie -o " + dir + "/adapter.o " + dir +
                                  "/qcd_crazyflie.c");
  EXPECT_EQ(cc.status, 0) << cc.output;
}

/// A run of the case's trajectory, disturbance-free, flown by `law`, as a record whose x, y, z channels carry
/// the reference (the exported controller has no telemetry; the requirements below read positions only).
template <class Law>
ClosedLoopRecord record_run(const app::Case& c, Law&& law, SimStatus* status) {
  const ReferenceTrajectory& traj = c.closed_loop->trajectory;
  struct Adapter {
    Law& law;
    const ReferenceTrajectory& traj;
    Vec3<double> last = Vec3<double>::Zero();
    Vec12<double> measured = Vec12<double>::Zero();
    Vec4<double> command(double t, const Vec12<double>& x, const double& omega_bar) {
      const FlightReference<double> r = to_flight_reference<double>(evaluate(traj, t));
      last = r.pos;
      measured = x;
      return law(x, omega_bar, r);
    }
    Vec3<double> reference_position() const { return last; }
  } adapter{law, traj};
  NoDisturbance<double> none;
  ClosedLoopRecord rec;
  std::array<ChannelTelemetry<double>, kChannelCount> tel{};
  const SimResult r = simulate(c.vehicle, c.sim, c.initial_state, adapter, none, [&](const StepView<double>& v) {
    const Reference rr = evaluate(traj, v.t);
    tel[kChX].ref = rr.pos(0);
    tel[kChY].ref = rr.pos(1);
    tel[kChZ].ref = rr.pos(2);
    rec.add(ClosedLoopView<double>{v, tel, adapter.measured});
  });
  *status = r.status;
  return rec;
}

/// Per position channel (x, y, z): settling time and RMSE of a run of `c` flown by `law`.
template <class Law>
std::array<ChannelMetrics, 3> fly(const app::Case& c, Law&& law, SimStatus* status) {
  const ClosedLoopRecord rec = record_run(c, law, status);
  const Channel channel[3] = {kChX, kChY, kChZ};
  const int state[3] = {kX, kY, kZ};
  std::array<ChannelMetrics, 3> m;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> out;
    for (const Vec12<double>& x : rec.state) out.push_back(x(state[a]));
    m[a] = channel_metrics(rec.t, rec.ref[channel[a]], out, {});
  }
  return m;
}

void expect_closed_loop_matches(bool single, double rel) {
  const std::string dir = testing::fresh_dir(std::string("export/closed_loop_") + (single ? "float" : "double"));
  const std::string case_file = kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml";
  const CommandRun e = run_qcd("export " + case_file + " --target c --out " + dir + (single ? " --float" : ""));
  ASSERT_EQ(e.status, 0) << e.output;
  codegen::HostController cc(dir, single, QCD_HOST_CC);
  ASSERT_TRUE(cc.ok()) << cc.error();
  const app::Case c = app::load_case(case_file);
  // The library controller with the export's operators (the same SOE horizon).
  FractionalOptions f = c.closed_loop->controller.fractional;
  codegen::ExportOptions defaults;
  defaults.dt = c.sim.dt_ctrl;
  f.horizon = codegen::export_horizon_steps(defaults);
  FlightController<double, FractionalOperatorWithRate<double>> lib(
      c.closed_loop->controller, c.sim.dt_ctrl,
      [&](const double& order) { return FractionalOperatorWithRate<double>(order, c.sim.dt_ctrl, f); });
  SimStatus s_lib, s_c;
  const auto m_lib = fly(c, [&](const Vec12<double>& x, double w, const FlightReference<double>& r) { return lib.command(r, x, w); }, &s_lib);
  const auto m_c = fly(c, [&](const Vec12<double>& x, double w, const FlightReference<double>& r) { return cc.step(x, w, r); }, &s_c);
  ASSERT_EQ(s_lib, SimStatus::ok);
  ASSERT_EQ(s_c, SimStatus::ok);
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    std::printf("%s %s: RMSE %.6g (library %.6g), settling %s (library %s)\n", single ? "float" : "double", names[a],
                m_c[a].rmse.value_or(-1), m_lib[a].rmse.value_or(-1),
                m_c[a].settling_time ? std::to_string(*m_c[a].settling_time).c_str() : "none",
                m_lib[a].settling_time ? std::to_string(*m_lib[a].settling_time).c_str() : "none");
    ASSERT_TRUE(m_lib[a].rmse && m_c[a].rmse);
    EXPECT_NEAR(*m_c[a].rmse, *m_lib[a].rmse, rel * *m_lib[a].rmse) << names[a];
    EXPECT_EQ(m_c[a].settling_time.has_value(), m_lib[a].settling_time.has_value()) << names[a];
    if (m_c[a].settling_time && m_lib[a].settling_time) {
      EXPECT_NEAR(*m_c[a].settling_time, *m_lib[a].settling_time, std::max(rel * *m_lib[a].settling_time, 2 * c.sim.dt_ctrl))
          << names[a];
    }
  }
}

// SPEC 11's requirements of a case (SMC-BS, tests/app/cases/requirements_smc_bs.yaml),
// the export closed around qcd's plant: in double every robustness equals the
// library's (the code is the library's arithmetic); in float each requirement
// the library's controller satisfies is satisfied and the one it fails is
// failed — the robustness values differ by a few per cent (measured 2026-12-18:
// settle_x 0.01626 vs 0.01689, tilt -0.211 vs -0.196), because a sliding mode
// with sign switching lets runs part at rounding level.
void expect_requirements_as_the_library(bool single) {
  const std::string case_file = std::string(QCD_SOURCE_DIR) + "/tests/app/cases/requirements_smc_bs.yaml";
  const std::string dir = testing::fresh_dir(std::string("export/requirements_") + (single ? "float" : "double"));
  const CommandRun e = run_qcd("export " + case_file + " --target c --out " + dir + (single ? " --float" : ""));
  ASSERT_EQ(e.status, 0) << e.output;
  codegen::HostController cc(dir, single, QCD_HOST_CC);
  ASSERT_TRUE(cc.ok()) << cc.error();
  const app::Case c = app::load_case(case_file);
  const app::CaseRequirements reqs = app::read_requirements(c);
  ASSERT_FALSE(reqs.list.empty());
  FlightController<double, FractionalOperatorWithRate<double>> lib(
      c.closed_loop->controller, c.sim.dt_ctrl,
      [&](const double& order) { return FractionalOperatorWithRate<double>(order, c.sim.dt_ctrl, c.closed_loop->controller.fractional); });
  SimStatus s_lib, s_c;
  const ClosedLoopRecord r_lib =
      record_run(c, [&](const Vec12<double>& x, double w, const FlightReference<double>& r) { return lib.command(r, x, w); }, &s_lib);
  const ClosedLoopRecord r_c =
      record_run(c, [&](const Vec12<double>& x, double w, const FlightReference<double>& r) { return cc.step(x, w, r); }, &s_c);
  ASSERT_EQ(s_lib, SimStatus::ok);
  ASSERT_EQ(s_c, SimStatus::ok);
  const SignalTable<double> t_lib = app::requirement_table(r_lib, app::closed_loop_rows(r_lib), reqs.envelope);
  const SignalTable<double> t_c = app::requirement_table(r_c, app::closed_loop_rows(r_c), reqs.envelope);
  for (const auto& q : reqs.list) {
    const double a = q.formula.robustness(t_lib), b = q.formula.robustness(t_c);
    std::printf("requirement %s: library %.6g, %s export %.6g\n", q.name.c_str(), a, single ? "float" : "double", b);
    EXPECT_EQ(a > 0.0, b > 0.0) << q.name;
    if (!single) {
      EXPECT_NEAR(b, a, 1e-12 * std::max(1.0, std::abs(a))) << q.name;
    }
  }
}

TEST(Export, DoubleClosedLoopHasTheLibrarysRequirementRobustness) { expect_requirements_as_the_library(false); }
TEST(Export, FloatClosedLoopMeetsTheCasesRequirementsAsTheLibraryDoes) { expect_requirements_as_the_library(true); }

TEST(Export, DoubleClosedAroundTheLibraryPlantFliesAsTheLibraryWithinOnePercent) { expect_closed_loop_matches(false, 0.01); }
TEST(Export, FloatClosedAroundTheLibraryPlantFliesAsTheLibraryWithinOnePercent) { expect_closed_loop_matches(true, 0.01); }

// Cortex-M4F (the Crazyflie's STM32F405: 1 MB flash, 192 KB RAM of which the
// stock firmware leaves tens of KB free): the float controller and the
// adapter build without warnings; budget 16 KB of flash (code + tables) and
// 8 KB of static RAM for the controller beside the firmware.
TEST(Export, FloatControllerCrossCompilesForCortexM4WithinItsBudget) {
  ASSERT_NE(std::string(QCD_ARM_CC), "QCD_ARM_CC-NOTFOUND") << "arm-none-eabi-gcc is missing: run scripts/setup";
  const std::string dir = testing::fresh_dir("export/cortex_m4");
  const CommandRun e = run_qcd("export " + kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml --target c --float --out " + dir);
  ASSERT_EQ(e.status, 0) << e.output;
  const std::string flags = " -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -Wall -Wextra -Werror ";
  const CommandRun c1 = run_shell(std::string(QCD_ARM_CC) + flags + "-std=c99 -pedantic -c " + dir + "/qcd_controller.c -o " +
                                  dir + "/ctrl.o");
  ASSERT_EQ(c1.status, 0) << c1.output;
  const CommandRun c2 = run_shell(std::string(QCD_ARM_CC) + flags + "-std=gnu11 -I" + dir + " -I" + std::string(QCD_SOURCE_DIR) +
                                  "/tests/codegen/crazyflie -c " + dir + "/qcd_crazyflie.c -o " + dir + "/adapter.o");
  ASSERT_EQ(c2.status, 0) << c2.output;
  const CommandRun size = run_shell(std::string(QCD_ARM_SIZE) + " " + dir + "/ctrl.o " + dir + "/adapter.o");
  ASSERT_EQ(size.status, 0) << size.output;
  long text[2] = {0, 0}, data[2] = {0, 0}, bss[2] = {0, 0};
  std::istringstream lines(size.output);
  std::string line;
  std::getline(lines, line);  // header
  for (int i = 0; i < 2 && std::getline(lines, line); ++i) std::sscanf(line.c_str(), "%ld %ld %ld", &text[i], &data[i], &bss[i]);
  std::printf("Cortex-M4F, -O2: controller .text+.rodata %ld B, .data %ld B; adapter .text %ld B, .bss %ld B (one "
              "qcd_controller)\n",
              text[0], data[0], text[1], bss[1]);
  EXPECT_LT(text[0] + text[1], 16 * 1024);
  EXPECT_LT(data[0] + data[1] + bss[0] + bss[1], 8 * 1024);
  EXPECT_GT(bss[1], 0) << "the adapter's controller state is static";
}

// The float export on an emulated Cortex-M4 (qemu-system-arm -M mps2-an386,
// newlib's libm and semihosted stdio): the replay of all 65,002 steps passes
// with the float tolerance, and the instructions per control step, counted
// with -icount shift=0 (one instruction per virtual ns; SysTick counts the
// board's 25 MHz clock, 40 instructions a tick), fit the budget: 12,000
// instructions is 10 % of a 1 kHz loop at 168 MHz at 1.4 cycles per instruction.
TEST(Export, FloatReplaysOnAnEmulatedCortexM4AndFitsTenPercentOfA1kHzLoop) {
  ASSERT_NE(std::string(QCD_QEMU_ARM), "QCD_QEMU_ARM-NOTFOUND") << "qemu-system-arm is missing: run scripts/setup";
  ASSERT_NE(std::string(QCD_ARM_CC), "QCD_ARM_CC-NOTFOUND") << "arm-none-eabi-gcc is missing: run scripts/setup";
  const std::string dir = testing::fresh_dir("export/qemu_m4");
  const CommandRun e = run_qcd("export " + kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml --target c --float --out " + dir);
  ASSERT_EQ(e.status, 0) << e.output;
  const std::string m4 = std::string(QCD_SOURCE_DIR) + "/tests/codegen/cortex_m4/";
  const std::string flags = " -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 ";
  const CommandRun crt0 = run_shell(std::string(QCD_ARM_CC) + flags + "-print-file-name=rdimon-crt0.o");
  std::string crt0_path = crt0.output.substr(0, crt0.output.find('\n'));
  ASSERT_TRUE(fs::exists(crt0_path)) << crt0.output;
  const std::string link = " -std=gnu11 --specs=rdimon.specs -nostartfiles -T " + m4 + "mps2_an386.ld " + m4 + "startup.c " +
                           dir + "/qcd_controller.c ";
  const CommandRun b1 = run_shell(std::string(QCD_ARM_CC) + flags + link + dir + "/qcd_replay.c " + crt0_path + " -lm -o " + dir +
                                  "/replay.elf");
  ASSERT_EQ(b1.status, 0) << b1.output;
  const CommandRun b2 = run_shell(std::string(QCD_ARM_CC) + flags + link + "-I" + dir + " " + m4 + "count_steps.c " + crt0_path +
                                  " -lm -o " + dir + "/count.elf");
  ASSERT_EQ(b2.status, 0) << b2.output;
  const std::string qemu = std::string(QCD_QEMU_ARM) + " -M mps2-an386 -nographic -monitor none -serial none ";
  char tol[64];
  std::snprintf(tol, sizeof tol, ",arg=%.3g,arg=%.3g,arg=1", kFloatTolerance, kFloatBand);
  const CommandRun replay = run_shell("cd " + dir + " && " + qemu + "-semihosting-config enable=on,target=native,arg=replay," +
                                      "arg=qcd_vectors.txt" + tol + " -kernel replay.elf");
  std::printf("Cortex-M4 (qemu): %s", replay.output.c_str());
  EXPECT_EQ(replay.status, 0) << replay.output;
  EXPECT_NE(replay.output.find("steps 65002"), std::string::npos) << replay.output;
  EXPECT_NE(replay.output.find("mismatches 0 "), std::string::npos) << replay.output;
  const CommandRun count = run_shell(qemu + "-icount shift=0 -semihosting-config enable=on,target=native -kernel " + dir +
                                     "/count.elf");
  ASSERT_EQ(count.status, 0) << count.output;
  double per_step = 0.0;
  const std::size_t at = count.output.find("instructions_per_step ");
  ASSERT_NE(at, std::string::npos) << count.output;
  per_step = std::atof(count.output.c_str() + at + 22);
  std::printf("Cortex-M4 (qemu -icount): %.0f instructions per control step\n", per_step);
  EXPECT_GT(per_step, 1000.0) << "the count must see the SOE loops";
  EXPECT_LT(per_step, 12000.0);
}

// The adapter's mapping, checked on the host: one firmware call with a fixed
// state (deg, legacy inverted pitch, gyro in deg/s) against the same step
// mapped here — φ = roll, θ = −pitch, ψ = yaw in rad, Euler rates from the
// body rates — through the library controller, the nominal vehicle's inverse
// mixing and thrust curve (core's actuator_command). A Crazyflie-like case.
TEST(Export, CrazyflieAdapterMapsUnitsFramesAndThrustCurveAsTheLibraryDoes) {
  const std::string dir = testing::fresh_dir("export/crazyflie_map");
  // Gains sized for a 27 g vehicle (attitude inputs of order 0.01 N), so that no rotor saturates.
  const std::string text =
      "name: cf\nvehicle: crazyflie2\nduration: 1.0\ncontroller:\n  type: smc_bs\n  nominal_vehicle: crazyflie2\n"
      "  switching: sat\n  boundary_layer: 0.5\n  gains:\n"
      "    x: {lambda: 1, k: 0.2, eta: 1}\n    y: {lambda: 1, k: 0.2, eta: 1}\n    z: {lambda: 2, k: 0.5, eta: 1}\n"
      "    phi: {lambda: 0.004, k: 0.002, eta: 4}\n    theta: {lambda: 0.004, k: 0.002, eta: 4}\n"
      "    psi: {lambda: 0.0002, k: 0.0001, eta: 2}\n"
      "trajectory: {type: step, from: [0, 0, 0], to: [0, 0, 1], smoothing_time: 0, psi: 0}\n";
  std::ofstream(dir + "/cf.yaml") << text;
  const CommandRun e = run_qcd("export " + dir + "/cf.yaml --target c --float --out " + dir);
  ASSERT_EQ(e.status, 0) << e.output;
  const CommandRun cc = run_shell(std::string(QCD_HOST_CC) + " -std=gnu11 -O2 -Wall -Wextra -Werror -I" + dir + " -I" +
                                  std::string(QCD_SOURCE_DIR) + "/tests/codegen/crazyflie -o " + dir + "/drive " + dir +
                                  "/qcd_crazyflie.c " + dir + "/qcd_controller.c " + std::string(QCD_SOURCE_DIR) +
                                  "/tests/codegen/crazyflie/drive_adapter.c -lm");
  ASSERT_EQ(cc.status, 0) << cc.output;
  const CommandRun run = run_shell(dir + "/drive");
  ASSERT_EQ(run.status, 0) << run.output;
  int mode = -1;
  double forces[4] = {-1, -1, -1, -1};
  ASSERT_EQ(std::sscanf(run.output.c_str(), "mode %d forces %lf %lf %lf %lf", &mode, &forces[0], &forces[1], &forces[2],
                        &forces[3]),
            5)
      << run.output;
  EXPECT_EQ(mode, 2) << "controlModeForce";
  // The same step here.
  const app::Case c = app::load_case(dir + "/cf.yaml");
  const double d2r = M_PI / 180.0, phi = 10.0 * d2r, theta = 5.0 * d2r, psi = 20.0 * d2r;
  const double p = 5.0 * d2r, q = -3.0 * d2r, r = 2.0 * d2r;
  Vec12<double> x;
  x << phi, p + (q * std::sin(phi) + r * std::cos(phi)) * std::tan(theta), theta, q * std::cos(phi) - r * std::sin(phi), psi,
      (q * std::sin(phi) + r * std::cos(phi)) / std::cos(theta), 0.5, -0.03, 0.1, 0.01, -0.2, 0.02;
  FlightReference<double> ref;
  ref.pos = Vec3<double>(0.0, 0.0, 1.0);
  FlightController<double, FractionalOperatorWithRate<double>> lib(
      c.closed_loop->controller, c.sim.dt_ctrl,
      [&](const double& order) { return FractionalOperatorWithRate<double>(order, c.sim.dt_ctrl, c.closed_loop->controller.fractional); });
  const Vec4<double> u = lib.command(ref, x, 0.0);
  const QuadParams& nominal = c.closed_loop->controller.nominal;
  const Vec4<double> expected = actuator_command(nominal.layout, nominal.actuator, wrench_from_inputs(u, nominal.l)).state;
  for (int i = 0; i < 4; ++i) {
    std::printf("motor %d: adapter %.7f, library %.7f\n", i + 1, forces[i], expected(i));
    EXPECT_NEAR(forces[i], expected(i), 1e-5) << "motor " << i + 1;
  }
  EXPECT_GT(expected.maxCoeff() - expected.minCoeff(), 1e-3) << "a state that asks the rotors for different thrusts";
}

/// A controller file (SPEC §14) of PFOID-SMC-BS with the seed's Table 2 gains
/// in the design's settings (first-order reaching, tanh, Φ = 1) on the paper
/// vehicle at `dt`, k_x = 17.5 so that the exported constants show it.
app::ControllerFile design_like_file(double dt) {
  app::ControllerFile f;
  f.config = seed_controller_config(ControllerType::pfoid_smc_bs);
  f.config.nominal = paper_params();
  f.config.reaching = Reaching::first_order;
  f.config.switching = Switching::tanh;
  f.config.boundary_layer = 1.0;
  f.config.gains[kChX].k = 17.5;
  f.dt_ctrl = dt;
  return f;
}

// A controller file (the output of `qcd synthesize` / `qcd design`) exports
// the whole law it holds: its gains, its switching function and Φ, its
// reaching form, thrust floor and period are the ones in the code.
TEST(Export, AControllerFileExportsItsWholeLaw) {
  const std::string dir = testing::fresh_dir("export/controller_file");
  app::ControllerFile f = design_like_file(0.002);
  f.config.thrust_floor = 0.125;
  std::ofstream(dir + "/gains.yaml") << app::controller_file_yaml(f, "written for the test");
  const CommandRun e = run_qcd("export " + dir + "/gains.yaml --target c --out " + dir + "/out");
  ASSERT_EQ(e.status, 0) << e.output;
  const std::string code = testing::slurp(dir + "/out/qcd_controller.c");
  EXPECT_NE(code.find("static const qcd_real K[6] = {QCD_R(19.0), QCD_R(19.0), QCD_R(20.0), QCD_R(20.0),\n    QCD_R(17.5), "
                      "QCD_R(20.0)}"),
            std::string::npos)
      << code.substr(0, 1200);
  EXPECT_NE(code.find("static const qcd_real PHI = QCD_R(1.0);"), std::string::npos);
  EXPECT_NE(code.find("THRUST_FLOOR = QCD_R(0.125)"), std::string::npos);
  EXPECT_NE(code.find("static const qcd_real H = QCD_R(0.002)"), std::string::npos);
  EXPECT_NE(code.find("tanh"), std::string::npos);
  EXPECT_NE(code.find("u = known / bkd + LAMBDA[ch] * sigma + K[ch] * switching(c, sigma);"), std::string::npos)
      << "first-order reaching";
  EXPECT_EQ(code.find("GAMMA[ch] * s_dot + known"), std::string::npos) << "not the seed's second-order form";
  EXPECT_EQ(testing::slurp(dir + "/out/qcd_controller.h").rfind("/* qcd_controller.h:", 0), 0u) << "no warning line";
}

// A controller whose check flight diverges is not exported (exit 2, naming
// the flight, nothing written) unless --allow-diverging, and then the
// header's first line says so. The law: the seed's gains sampled at 50 ms,
// which the run's own status (SPEC §10 divergence) shows diverging.
TEST(Export, ADivergingCheckFlightIsRefusedUnlessAllowedAndThenMarked) {
  const std::string dir = testing::fresh_dir("export/diverging");
  app::ControllerFile f = design_like_file(0.05);
  f.config.switching = Switching::sign;
  f.config.reaching = Reaching::second_order;
  std::ofstream(dir + "/gains.yaml") << app::controller_file_yaml(f, "diverges");
  // The independent check: the same law flown by simulate diverges.
  std::ofstream(dir + "/fly.yaml") << "vehicle: paper\nduration: 15\ncontroller: gains.yaml\n"
                                      "trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1], smoothing_time: 2}\n";
  const CommandRun sim = run_qcd("simulate " + dir + "/fly.yaml --no-plots --out " + dir + "/sim");
  ASSERT_EQ(sim.status, 0) << sim.output;
  ASSERT_NE(testing::slurp(dir + "/sim/summary.json").find("\"status\": \"diverged\""), std::string::npos);
  CommandRun e = run_qcd("export " + dir + "/gains.yaml --target c --out " + dir + "/out");
  EXPECT_EQ(e.status, 2) << e.output;
  EXPECT_NE(e.output.find("refusing to export a controller whose check flight diverges (gains (15 s) diverged at t = "),
            std::string::npos)
      << e.output;
  EXPECT_NE(e.output.find("--allow-diverging"), std::string::npos) << e.output;
  EXPECT_FALSE(fs::exists(dir + "/out/qcd_controller.h"));
  e = run_qcd("export " + dir + "/gains.yaml --target c --allow-diverging --out " + dir + "/out");
  ASSERT_EQ(e.status, 0) << e.output;
  EXPECT_EQ(testing::slurp(dir + "/out/qcd_controller.h").rfind("/* WARNING: this controller DIVERGED in its check flight (", 0),
            0u)
      << testing::slurp(dir + "/out/qcd_controller.h").substr(0, 300);
}

TEST(Export, BadInputExitsTwoWithNothingWritten) {
  const std::string dir = testing::fresh_dir("export/bad");
  const auto expect_bad = [&](const std::string& yaml, const std::string& piece) {
    std::ofstream(dir + "/case.yaml") << yaml;
    const CommandRun r = run_qcd("export " + dir + "/case.yaml --target c --out " + dir + "/out");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(piece), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/out/qcd_controller.c"));
  };
  const std::string base = testing::slurp(kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml");
  // No controller to export.
  expect_bad("name: open\nvehicle: paper\nduration: 1\ncontroller: open_loop\ninputs:\n  constant: {u_z: 10.976}\n",
             "to export");
  // Gains that fail validation: the case loader names the key.
  std::string kd0 = base;
  kd0.replace(kd0.find("kd: 0.11"), 8, "kd: 0.0");
  expect_bad(kd0, "controller.gains.z.kd");
  std::string unknown = base;
  unknown.replace(unknown.find("type: pfoid_smc_bs"), 18, "type: lqr");
  expect_bad(unknown, "lqr");
  // A period the SOE weights cannot keep their tolerance for: 1 us over 1e7 s of flight is 1e13 steps.
  std::string fast = base;
  fast.replace(fast.find("dt_ctrl: 0.001"), 14, "dt_ctrl: 0.000001");
  fast.replace(fast.find("duration: 15.0"), 14, "duration: 0.01");
  std::ofstream(dir + "/case.yaml") << fast;
  CommandRun r = run_qcd("export " + dir + "/case.yaml --target c --horizon 1e7 --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("the SOE weights keep their tolerance over at most 1e9 steps"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/out/qcd_controller.c"));
  r = run_qcd("export " + kCases + "t1_pfoid_smc_bs_nominal_sen0p1.yaml --target rust --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("rust"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace qcd
