// The seed scenarios (issue 4): every case in cases/paper loads and runs,
// trajectory 1 without wind settles in x, y, z for the three controllers,
// a case run twice gives bit-identical CSV, and `qcd reproduce` writes a
// well-formed reproduction.json with every cell of the seed's Tables 3 and 4.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/motor_lag_sweep.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;

using qcd::testing::CommandRun;
using qcd::testing::run_qcd;

using qcd::testing::slurp;

std::string scratch(const std::string& name) { return qcd::testing::fresh_dir(name); }

const std::string kPaper = std::string(QCD_SOURCE_DIR) + "/cases/paper";

std::vector<std::string> paper_cases() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(kPaper))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// The scenarios issue 4 lists: T1 × 3 controllers × {nominal, wind}, PFOID with
// mass ±20 % × {nominal, wind}, T2 × 3 controllers; each at s_en = 1 and 0.1.
TEST(PaperCases, EveryScenarioIsPresentAndLoads) {
  std::set<std::string> cells;
  for (const auto& f : paper_cases()) {
    const Case c = load_case(f);
    ASSERT_TRUE(c.closed_loop.has_value()) << f;
    ASSERT_TRUE(c.closed_loop->reproduction.has_value()) << f;
    const auto& tag = *c.closed_loop->reproduction;
    cells.insert(std::to_string(tag.table) + std::string(seed_name(c.closed_loop->controller.type)) + tag.condition +
                 std::to_string(tag.uncertainty) + "/" + std::to_string(c.closed_loop->disturbances.external_scale));
    EXPECT_TRUE(c.closed_loop->warnings.empty()) << f;
    // The controller keeps the paper vehicle; only the plant's mass changes.
    EXPECT_DOUBLE_EQ(c.closed_loop->controller.nominal.m, 1.12) << f;
    EXPECT_NEAR(c.vehicle.m, 1.12 * (1 + tag.uncertainty / 100.0), 1e-12) << f;
  }
  EXPECT_EQ(cells.size(), 26u);
  EXPECT_EQ(paper_cases().size(), 26u);
}

// One line per run: status, divergence time, and for Table 3 cases the settling times of x, y, z.
void print_run(const Case& c, const ClosedLoopOutcome& out) {
  const auto settling = [&](int ch) {
    return out.metrics[ch].settling_time ? std::to_string(*out.metrics[ch].settling_time) : std::string("none");
  };
  std::printf("%-45s %s", c.name.c_str(), out.result.status == SimStatus::ok ? "ok" : "DIVERGED");
  if (out.result.status != SimStatus::ok) std::printf(" at %.3f s (%s)", out.result.diverged_at, out.result.reason.c_str());
  if (c.closed_loop->reproduction->table == 3 && out.result.status == SimStatus::ok)
    std::printf("  settling x %s y %s z %s", settling(kChX).c_str(), settling(kChY).c_str(), settling(kChZ).c_str());
  std::printf("\n");
}

// Every seed case loads and runs through the library (the whole set is what
// `qcd reproduce` runs); the settling times are printed. At s_en = 0.1 every
// run flies to the end. At s_en = 1 the printed dx = 18 m/s² exceeds what the
// 35° tilt limit can oppose (g·tan 35° = 6.9 m/s², SPEC §8's necessary
// condition), so a run may fly away: then it must be `diverged` by SPEC §10's
// position-error limit (50 m), with the recorded error at the limit, never by
// a numerical failure, and never `ok` beyond the limit.
TEST(PaperCases, EveryCaseLoadsAndRuns) {
  int flyaways = 0;
  for (const auto& f : paper_cases()) {
    const Case c = load_case(f);
    const ClosedLoopOutcome out = run_closed_loop_case(c);
    ASSERT_GT(out.record.size(), 1u) << f;
    print_run(c, out);
    const double s_en = c.closed_loop->disturbances.external_scale;
    double worst = 0.0;
    for (std::size_t k = 0; k < out.record.size(); ++k) {
      double e2 = 0.0;
      for (int ch : {kChX, kChY, kChZ}) e2 += out.record.err[ch][k] * out.record.err[ch][k];
      worst = std::max(worst, std::sqrt(e2));
    }
    EXPECT_LE(worst, 50.0) << f << ": a recorded position error beyond the limit";
    if (s_en < 0.5) {
      EXPECT_EQ(out.result.status, SimStatus::ok) << f;
    } else if (out.result.status == SimStatus::diverged) {
      ++flyaways;
      EXPECT_NE(out.result.reason.find("position error"), std::string::npos) << f << ": " << out.result.reason;
      EXPECT_GT(worst, 49.0) << f;  // the last recorded step is just inside the limit
    }
  }
  EXPECT_GT(flyaways, 0);
}

// Trajectory 1 without wind on the seed's plant (thrust as commanded, SPEC
// §2), for what each law predicts (issue 15). The predictions are closed
// forms of the disturbance-free loops, so every disturbance is off here (the
// seed's s_en = 0.1 terms are in `qcd reproduce`'s tables; with them the x/y
// relay chatters and no controller settles x, y — measured and reported there):
// - SMC-BS: ṡ = −βλs − βk·sign(s) reaches s = ε = ė + ηe = 0 in finite time,
//   then e decays as e^{−ηt}: it settles (2 %) in x, y and z.
// - PID-SMC: on σ = kp·e + ki∫e + kd·ė = 0, I = ∫e obeys kd·Ï + kp·İ + ki·I = 0,
//   roots r = (−kp ± sqrt(kp² − 4·kd·ki))/(2kd); e = İ decays with the slow
//   root r₁ (z: kp = 10, ki = 1.05, kd = 0.11 → r₁ = −0.1055 1/s, a 9.5 s time
//   constant), so z is still outside the band at 15 s while x, y (where the
//   tilt limit keeps the integral small) settle. Asserted: z's decay rate over
//   the last 8 s is r₁ within 20 % (measured: −0.1051 against −0.1051 1/s).
// - PFOID-SMC-BS: s̈ = −kd·β·λ·s − kd·β·k·sign(ṡ) − kd·d is a Coulomb-friction
//   oscillator; it stops anywhere in |s| ≤ (βk + d⁺)/(βλ) (SPEC §8), d⁺ = 0
//   here: asserted per channel at the end of the run.
TEST(PaperCases, Trajectory1SettlesWithoutWind) {
  int checked = 0;
  for (const auto& f : paper_cases()) {
    const Case raw = load_case(f);
    const auto& tag = *raw.closed_loop->reproduction;
    if (!(tag.table == 3 && tag.condition == "nominal" && tag.uncertainty == 0 &&
          raw.closed_loop->disturbances.external_scale < 0.5))
      continue;
    ASSERT_FALSE(raw.vehicle.actuator.thrust_lagged()) << f << ": the seed's plant";
    const Case c = without_disturbances(raw);
    const ClosedLoopOutcome out = run_closed_loop_case(c);
    ASSERT_EQ(out.result.status, SimStatus::ok) << f;
    ++checked;
    const ControllerType type = c.closed_loop->controller.type;
    const auto settle = [&](int ch) { return out.metrics[ch].settling_time; };
    const auto final_error = [&](int ch) { return std::abs(1.0 - out.record.state.back()(kChannelState[ch])); };
    std::printf("%-40s settling x %s y %s z %s; final |e| x %.4f y %.4f z %.4f m\n", c.name.c_str(),
                settle(kChX) ? std::to_string(*settle(kChX)).c_str() : "none",
                settle(kChY) ? std::to_string(*settle(kChY)).c_str() : "none",
                settle(kChZ) ? std::to_string(*settle(kChZ)).c_str() : "none", final_error(kChX), final_error(kChY),
                final_error(kChZ));
    if (type == ControllerType::smc_bs) {
      for (int ch : {kChX, kChY, kChZ}) {
        EXPECT_TRUE(settle(ch).has_value()) << kChannelNames[ch];
        EXPECT_LT(final_error(ch), 0.02) << kChannelNames[ch];
      }
    } else if (type == ControllerType::pid_smc) {
      for (int ch : {kChX, kChY}) {
        EXPECT_TRUE(settle(ch).has_value()) << kChannelNames[ch];
        EXPECT_LT(final_error(ch), 0.02) << kChannelNames[ch];
      }
      const auto& g = c.closed_loop->controller.gains[kChZ];
      const double r1 = (-g.kp + std::sqrt(g.kp * g.kp - 4.0 * g.kd * g.ki)) / (2.0 * g.kd);
      const std::size_t n = out.record.size(), k7 = std::size_t(std::lround(7.0 / c.sim.dt_ctrl));
      const double e7 = out.record.err[kChZ][k7], e15 = out.record.err[kChZ][n - 1];
      ASSERT_GT(e7 * e15, 0.0) << "z error changed sign";
      const double rate = std::log(e15 / e7) / (out.record.t[n - 1] - out.record.t[k7]);
      std::printf("  PID-SMC z: decay rate %.4f 1/s, closed form r1 = %.4f 1/s (e_z(7 s) = %.4f, e_z(15 s) = %.4f m)\n",
                  rate, r1, e7, e15);
      EXPECT_NEAR(rate, r1, 0.2 * std::abs(r1));
    } else {
      for (int ch : {kChX, kChY, kChZ, kChPhi, kChTheta, kChPsi}) {
        const auto& g = c.closed_loop->controller.gains[ch];
        const double band = g.k / g.lambda;  // (βk + d⁺)/(βλ) with d⁺ = 0
        const double s_end = out.record.s[ch].back();
        std::printf("  PFOID %s: s at the end %.4g, friction band |s| <= %.4g\n",
                    std::string(kChannelNames[ch]).c_str(), s_end, band);
        EXPECT_LE(std::abs(s_end), band) << kChannelNames[ch];
      }
    }
  }
  EXPECT_EQ(checked, 3);
}

// The motor-lag finding (issue 15, SPEC §9 item 8), disturbances off, the
// seed's gains: on the seed's plant (thrust as commanded) SMC-BS holds x and y
// inside the 2 % band (peak-to-peak over the last 3 s < 0.02 m); with the
// thrust lagged 20 ms its x/y switching terms limit-cycle (> 0.1 m).
TEST(PaperCases, MotorLagTurnsTheSwitchingTermsIntoALimitCycle) {
  const Case c = without_disturbances(load_case(kPaper + "/t1_smc_bs_nominal_sen0p1.yaml"));
  const ClosedLoopOutcome seed_plant = run_closed_loop_case(c);
  const ClosedLoopOutcome lagged = run_closed_loop_case(with_motor_lag(c, 0.020));
  ASSERT_EQ(seed_plant.result.status, SimStatus::ok);
  ASSERT_EQ(lagged.result.status, SimStatus::ok);
  for (int ch : {kChX, kChY}) {
    const double r0 = *seed_plant.metrics[ch].residual_oscillation, r20 = *lagged.metrics[ch].residual_oscillation;
    std::printf("SMC-BS %s residual oscillation: %.4f m on the seed's plant, %.4f m with T_m = 20 ms\n",
                std::string(kChannelNames[ch]).c_str(), r0, r20);
    EXPECT_LT(r0, 0.02) << kChannelNames[ch];
    EXPECT_GT(r20, 0.1) << kChannelNames[ch];
  }
}

// A flyaway through the command line (SPEC §10): the seed's SMC-BS at s_en = 1
// (dx = 18 m/s² > g·tan 35°) leaves the 50 m position-error limit. Exit 0,
// `diverged` with reason and time, every metric null, no metrics table; the
// time agrees with the trajectory written up to then.
TEST(PaperCases, FlyawayIsADivergedResultWithoutMetrics) {
  const std::string dir = scratch("flyaway");
  const CommandRun r = run_qcd("simulate " + kPaper + "/t1_smc_bs_nominal_sen1.yaml --out " + dir + " --no-plots");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir + "/summary.json"));
  EXPECT_EQ(j["status"], "diverged");
  EXPECT_NE(j["diverged_reason"].get<std::string>().find("position error"), std::string::npos) << j.dump();
  for (const auto& [channel, m] : j["metrics"].items())
    for (const auto& [name, v] : m.items()) EXPECT_TRUE(v.is_null()) << channel << "." << name;
  EXPECT_NE(r.output.find("diverged at t = "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("rmse"), std::string::npos) << "no metrics table for a diverged run: " << r.output;
  const CsvTable t = read_csv(dir + "/trajectory.csv", {"t", "x_err", "y_err", "z_err"});
  const auto& last = t.rows.back();
  const double ex = last[t.column_index("x_err")], ey = last[t.column_index("y_err")], ez = last[t.column_index("z_err")];
  const double e = std::sqrt(ex * ex + ey * ey + ez * ez);
  EXPECT_GT(e, 49.0);
  EXPECT_LE(e, 50.0);
  EXPECT_NEAR(j["diverged_at"].get<double>(), last[t.column_index("t")] + 1e-3, 1e-9);  // the step after the last row
}

TEST(PaperCases, SameCaseTwiceGivesBitIdenticalCsv) {
  // A case with every random source on: the seed's `rand` term and measurement noise.
  const std::string dir = scratch("repeat_case");
  fs::create_directories(dir);
  std::string text = slurp(kPaper + "/t1_pfoid_smc_bs_wind_sen1.yaml");
  text = text.substr(0, text.find("reproduction:"));
  const auto pos = text.find("  seed: 1\n");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 10, "  seed: 7\n  measurement_sigma: {phi: 0.001, theta: 0.001, z: 0.002, x: 0.002, y: 0.002}\n");
  text.replace(text.find("duration: 15.0"), 14, "duration: 3.0");
  std::ofstream(dir + "/noisy.yaml") << text;
  const CommandRun a = run_qcd("simulate " + dir + "/noisy.yaml --out " + dir + "/a --no-plots");
  const CommandRun b = run_qcd("simulate " + dir + "/noisy.yaml --out " + dir + "/b --no-plots");
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  const std::string ca = slurp(dir + "/a/trajectory.csv"), cb = slurp(dir + "/b/trajectory.csv");
  EXPECT_GT(ca.size(), 1000u);
  EXPECT_EQ(ca, cb);
  // and a different seed gives a different run (the noise is really drawn)
  std::string other = text;
  other.replace(other.find("  seed: 7\n"), 10, "  seed: 8\n");
  std::ofstream(dir + "/other.yaml") << other;
  ASSERT_EQ(run_qcd("simulate " + dir + "/other.yaml --out " + dir + "/c --no-plots").status, 0);
  EXPECT_NE(ca, slurp(dir + "/c/trajectory.csv"));
  // SPEC §10 columns
  const CsvTable t = read_csv(dir + "/a/trajectory.csv");
  ASSERT_EQ(t.columns.size(), 1u + 12 + 4 + 4 + 24 + 4);
  EXPECT_EQ(t.columns[44], "y_s_dot");
  EXPECT_EQ(t.columns[21], "phi_ref");
  EXPECT_EQ(t.columns.back(), "u_psi_cmd");
  EXPECT_EQ(t.columns[45], "u_z_cmd");
  const auto summary = nlohmann::json::parse(slurp(dir + "/a/summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  for (const char* ch : {"x", "y", "z", "phi", "theta", "psi"})
    for (const char* m : {"rise_time", "overshoot", "settling_time", "steady_state_error", "rmse", "control_effort",
                          "chattering", "residual_oscillation"})
      EXPECT_TRUE(summary["metrics"][ch].contains(m)) << ch << "." << m;
  // the metrics table goes to stdout
  EXPECT_NE(a.output.find("channel"), std::string::npos);
  EXPECT_NE(a.output.find("rmse"), std::string::npos);
}

TEST(PaperCases, ThinBoundaryLayerWarns) {
  const std::string dir = scratch("thin_layer");
  fs::create_directories(dir);
  std::string text = slurp(kPaper + "/t1_smc_bs_nominal_sen1.yaml");
  text = text.substr(0, text.find("reproduction:"));
  text.replace(text.find("switching: sign"), 15, "switching: tanh\n  boundary_layer: 0.01");
  text.replace(text.find("duration: 15.0"), 14, "duration: 0.1");
  std::ofstream(dir + "/thin.yaml") << text;
  const CommandRun r = run_qcd("simulate " + dir + "/thin.yaml --out " + dir + "/out --no-plots");
  EXPECT_EQ(r.status, 0) << r.output;
  // SPEC §5: Φ < 2·β·k·dt (SMC-BS): for φ, 2·(0.23/0.0119)·19·0.001 = 0.734
  EXPECT_NE(r.output.find("boundary layer 0.01 is thinner than 2*kd*beta*k*dt_ctrl = 0.7345 for channel phi"),
            std::string::npos)
      << r.output;
}

TEST(PaperCases, BadControllerKeyIsAnInputError) {
  const std::string dir = scratch("bad_controller");
  fs::create_directories(dir);
  std::string text = slurp(kPaper + "/t1_pid_smc_nominal_sen1.yaml");
  text.replace(text.find("switching: sign"), 15, "switching: sgn");
  std::ofstream(dir + "/bad.yaml") << text;
  const CommandRun r = run_qcd("simulate " + dir + "/bad.yaml --out " + dir + "/out");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("key 'controller.switching': expected one of sign, sat, tanh, found 'sgn'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir + "/out/trajectory.csv"));
}

TEST(Reproduce, WritesEveryCellOfTheSeedTables) {
  const std::string out = scratch("reproduce");
  const CommandRun r = run_qcd("reproduce --out " + out + "/reproduction --cases " + kPaper + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = nlohmann::json::parse(slurp(out + "/reproduction/reproduction.json"));
  ASSERT_TRUE(rows.is_array());
  // Table 3 has 35 rows and Table 4 three, six channels each, for two s_en.
  EXPECT_EQ(rows.size(), (35u + 3u) * 6u * 2u);
  std::set<std::string> keys;
  const std::set<std::string> metrics = {"rise_time", "overshoot", "settling_time", "steady_state_error", "rmse"};
  const std::set<std::string> channels = {"x", "y", "z", "phi", "theta", "psi"};
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 10u) << row.dump();
    EXPECT_TRUE(row["table"] == 3 || row["table"] == 4);
    EXPECT_TRUE(row["controller"] == "PFOIDSMCBS" || row["controller"] == "SMCBS" || row["controller"] == "PIDSMC");
    EXPECT_TRUE(row["condition"] == "nominal" || row["condition"] == "wind");
    EXPECT_TRUE(row["uncertainty"] == 0 || row["uncertainty"] == 20 || row["uncertainty"] == -20);
    EXPECT_TRUE(row["s_en"] == 1.0 || row["s_en"] == 0.1);
    EXPECT_TRUE(channels.count(row["channel"].get<std::string>()));
    EXPECT_TRUE(metrics.count(row["metric"].get<std::string>()));
    EXPECT_TRUE(row["seed"].is_number());
    EXPECT_TRUE(row["ours"].is_number() || row["ours"].is_null());
    keys.insert(row.dump());
  }
  EXPECT_EQ(keys.size(), rows.size()) << "duplicate rows";
  // Spot checks against the seed's tables: Table 4 PIDSMC x = 1.360, Table 3 PFOID rise x = 1.73.
  bool found4 = false, found3 = false;
  for (const auto& row : rows) {
    if (row["table"] == 4 && row["controller"] == "PIDSMC" && row["channel"] == "x" && row["s_en"] == 1.0) {
      EXPECT_DOUBLE_EQ(row["seed"].get<double>(), 1.360);
      EXPECT_TRUE(row["ours"].is_number() || row["ours"].is_null());
      found4 = true;
    }
    if (row["table"] == 3 && row["controller"] == "PFOIDSMCBS" && row["metric"] == "rise_time" &&
        row["uncertainty"] == 0 && row["channel"] == "x" && row["s_en"] == 0.1) {
      EXPECT_DOUBLE_EQ(row["seed"].get<double>(), 1.73);
      found3 = true;
    }
  }
  EXPECT_TRUE(found4 && found3);
  EXPECT_TRUE(fs::exists(out + "/reproduction/report.md"));
  EXPECT_TRUE(fs::exists(out + "/reproduction/index.html"));
  EXPECT_FALSE(fs::exists(out + "/index.html"));  // nothing beside --out: `qcd report` writes the index (issue 19)
  const std::string md = slurp(out + "/reproduction/report.md");
  EXPECT_NE(md.find("27.9"), std::string::npos);
  EXPECT_NE(md.find("Deviations from the seed"), std::string::npos);
  EXPECT_NE(md.find("With a motor lag"), std::string::npos);
  // Diverged runs are never shown with numbers: their cells carry the marker.
  for (const auto& row : rows) {
    if (row["s_en"] == 1.0 && row["controller"] == "SMCBS" && row["table"] == 3 && row["condition"] == "nominal") {
      EXPECT_TRUE(row["ours"].is_null()) << row.dump();  // the s_en = 1 SMC-BS run flies away (PaperCases above)
    }
  }
  EXPECT_NE(md.find("[run diverged]"), std::string::npos);
  // The motor-lag sweep: 2 groups × 3 controllers × 7 lags, and the finding
  // above where the sweep brackets it.
  const auto lag = nlohmann::json::parse(slurp(out + "/reproduction/motor_lag.json"));
  ASSERT_EQ(lag["runs"].size(), 42u);
  EXPECT_EQ(lag["motor_lags"].size(), 7u);
  for (const auto& run : lag["runs"]) {
    if (run["group"] != "trajectory 1, disturbances off" || run["controller"] != "SMCBS") continue;
    const double tm = run["motor_lag"].get<double>();
    if (tm == 0.0) {
      EXPECT_LT(run["metrics"]["x"]["residual_oscillation"].get<double>(), 0.02);
      EXPECT_TRUE(run["settled"].get<bool>());
    }
    if (tm == 0.02) {
      EXPECT_GT(run["metrics"]["x"]["residual_oscillation"].get<double>(), 0.1);
    }
  }
  EXPECT_EQ(lag["largest_settling_motor_lag"]["trajectory 1, disturbances off"]["SMCBS"], 0.0);
  // The same scenarios on one thread: the same bytes (the report's wall-clock
  // column is the only timing, and it is not in reproduction.json).
  const CommandRun one = run_qcd("reproduce --out " + out + "/one_thread --cases " + kPaper + " --threads 1");
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_TRUE(slurp(out + "/reproduction/reproduction.json") == slurp(out + "/one_thread/reproduction.json"));
#ifdef QCD_MPIEXEC
  // And on two MPI ranks (the scenarios and the motor-lag runs shared between
  // them): rank 0 writes the same bytes.
  const CommandRun two = qcd::testing::run_qcd_mpi(
      2, "reproduce --no-plots --out " + out + "/two_ranks --cases " + kPaper + " --threads 1");
  ASSERT_EQ(two.status, 0) << two.output;
  EXPECT_TRUE(slurp(out + "/reproduction/reproduction.json") == slurp(out + "/two_ranks/reproduction.json"));
  EXPECT_TRUE(slurp(out + "/reproduction/motor_lag.json") == slurp(out + "/two_ranks/motor_lag.json"));
  EXPECT_NE(slurp(out + "/two_ranks/report.md").find("on 2 MPI ranks × 1 threads"), std::string::npos);
#endif
}

}  // namespace
}  // namespace qcd::app
