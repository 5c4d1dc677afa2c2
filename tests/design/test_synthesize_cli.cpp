// `qcd synthesize` from the command line (issue 5): bad input exits 2 with
// one clear message and no output; `--fit` on a trajectory written by
// `qcd simulate` recovers the orders that produced it; gains.yaml drops into
// a case's controller.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "app/case_file.hpp"
#include "app/controller_file.hpp"
#include "app/yaml_reader.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

using qcd::testing::CommandRun;
using qcd::testing::run_qcd;

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::path(QCD_BINARY_DIR) / "test_scratch" / ("synthesize_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A short closed-loop case; `extra` appends sections.
std::string base_case(const std::string& extra, double a = 0.8, double b = 0.65) {
  char gains[512];
  std::snprintf(gains, sizeof gains,
                "  gains:\n    all: {kp: 6, ki: 1.0, kd: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: %g, b: %g}\n"
                "    phi: {kp: 9, ki: 1.24, kd: 0.33, lambda: 1, k: 19, a: %g, b: %g}\n"
                "    theta: {kp: 9, ki: 1.36, kd: 0.33, lambda: 1, k: 19, a: %g, b: %g}\n",
                a, b, a, b, a, b);
  return std::string("vehicle: paper\nduration: 2.0\ndt_ctrl: 0.002\ncontroller:\n  type: pfoid_smc_bs\n"
                     "  switching: tanh\n  boundary_layer: 1.0\n") +
         gains + "trajectory: {type: step, from: [0, 0, 0], to: [0, 0, 0.5], psi: 0.3}\n" + extra;
}

void expect_bad(const std::string& name, const std::string& case_text, const std::string& needle, const std::string& more = "",
                const std::string& file = "case.yaml") {
  const auto dir = scratch(name);
  write(dir / "case.yaml", case_text);
  const auto out = dir / "out";
  const CommandRun r = run_qcd("synthesize " + (dir / "case.yaml").string() + " --out " + out.string() + more);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos) << "the message names the file: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(out)) << "no partial output on bad input";
}

const std::string kScenarios = "scenarios:\n  - name: t1\n";

TEST(SynthesizeCli, InfeasibleBoundSetExits2) {
  expect_bad("infeasible",
             base_case(kScenarios + "synthesis:\n  bounds:\n    z: {lambda: [0, 5], kd: [0.01, 0.1]}\n"),
             "infeasible bound set");
}

TEST(SynthesizeCli, GainFixedOutsideItsBoundsExits2) {
  expect_bad("fixed_outside",
             base_case(kScenarios + "synthesis:\n  free: [kp, kd, lambda, k]\n  bounds:\n    y: {ki: [2, 3]}\n"),
             "y.ki: fixed at 1, outside its bounds [2, 3]");
}

TEST(SynthesizeCli, EmptyScenarioListExits2) {
  expect_bad("empty_scenarios", base_case("scenarios: []\n"), "expected at least one scenario, found an empty list");
}

TEST(SynthesizeCli, UnknownKeyInSynthesisExits2) {
  expect_bad("unknown_key", base_case(kScenarios + "synthesis:\n  max_iteration: 3\n"), "max_iteration");
}

TEST(SynthesizeCli, UnknownLineSearchExits2) {
  expect_bad("line_search", base_case(kScenarios + "synthesis:\n  line_search: cubicc\n"),
             "line_search': expected cubic or quadratic, found 'cubicc'");
}

/// Ceres' own counts from the FullReport in report.md: `key (N)` → N.
int report_count(const std::string& report, const std::string& key) {
  const auto at = report.find(key);
  if (at == std::string::npos) return -1;
  const auto open = report.find('(', at), close = report.find(')', open);
  return std::stoi(report.substr(open + 1, close - open - 1));
}
int report_value(const std::string& report, const std::string& key) {
  const auto at = report.find(key);
  return at == std::string::npos ? -1 : std::stoi(report.substr(at + key.size()));
}

// The quadratic line search asks Ceres for Jacobians only where a step was
// accepted (the start and each successful step); cubic, the default, also at
// its trial steps — a whole Jet run each (bench/RESULTS.md: 41 against 11 on
// the default case).
TEST(SynthesizeCli, QuadraticLineSearchEvaluatesJacobiansOnlyAtAcceptedSteps) {
  int jacobians[2] = {0, 0};
  for (const char* ls : {"cubic", "quadratic"}) {
    SCOPED_TRACE(ls);
    const auto dir = scratch(std::string("line_search_") + ls);
    write(dir / "case.yaml", base_case(kScenarios + "synthesis:\n  free: {z: [kp, kd], psi: [kp, kd]}\n"
                                       "  max_iterations: 6\n  gradient_check: false\n  line_search: " + ls + "\n"));
    const CommandRun r = run_qcd("synthesize " + (dir / "case.yaml").string() + " --out " + (dir / "out").string());
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string report = read(dir / "out" / "report.md");
    const int successful = report_value(report, "Successful steps"), line_search = report_value(report, "Line search steps");
    const int jacobian = report_count(report, "Jacobian & residual evaluation");
    ASSERT_GT(successful, 0) << report;
    ASSERT_GT(line_search, 0) << report;
    jacobians[ls[0] == 'q'] = jacobian;
    // Ceres counts the start among its "successful steps".
    if (ls[0] == 'q') EXPECT_EQ(jacobian, successful) << report;
    else EXPECT_GT(jacobian, successful) << report;
  }
  EXPECT_LT(jacobians[1], jacobians[0]);
}

// The seed's switching gains under a 20 ms motor lag with a thin boundary
// layer: the design run chatters and Ceres' first step is zero — it reports
// CONVERGENCE (parameter tolerance). qcd says the synthesis made no step.
TEST(SynthesizeCli, ASynthesisThatCannotMoveSaysSo) {
  const auto dir = scratch("stall");
  std::string text = read(std::string(QCD_SOURCE_DIR) + "/cases/paper/t1_pfoid_smc_bs_nominal_sen0p1.yaml");
  text = text.substr(0, text.find("reproduction:"));
  write(dir / "case.yaml", text + "scenarios:\n  - name: t1_lag20\n    motor_lag: 0.02\nsynthesis:\n"
                                  "  boundary_layer: 0.1\n  free: {all: [k, lambda]}\n  max_iterations: 3\n"
                                  "  gradient_check: false\n");
  const CommandRun r = run_qcd("synthesize " + (dir / "case.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("the synthesis made no step from the start"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(read(dir / "out" / "synthesis.json"));
  ASSERT_TRUE(j.contains("stall")) << j.dump(1);
  for (const auto& [name, p] : j["parameters"].items()) EXPECT_EQ(p["initial"], p["final"]) << name;
  const std::string report = read(dir / "out" / "report.md");
  EXPECT_NE(report.find("NOTE: the synthesis made no step"), std::string::npos);
  // The case's z.lambda (2) is below its stability bound: Ceres starts above it,
  // the "before" runs fly the case's own value, and the table shows both.
  EXPECT_EQ(j["parameters"]["z.lambda"]["initial"].get<double>() > 2.0, true);
  EXPECT_NE(report.find("| z.lambda | 2 | "), std::string::npos) << report;
  EXPECT_NE(report.find("parameters moved"), std::string::npos);
}

TEST(SynthesizeCli, DataCsvWithMissingColumnsExits2) {
  const auto dir = scratch("missing_columns_data");
  write(dir / "data.csv", "t,x,y,z\n0,0,0,0\n0.002,0,0,0\n");
  expect_bad("missing_columns", base_case(""), "phi", " --fit " + (dir / "data.csv").string(), "data.csv");
}

// End to end: simulate with a = 0.8, b = 0.65 (a z and yaw step: no tilt, a
// smooth cost), then fit the orders from a = b = 0.5 using only the written
// trajectory.csv.
TEST(SynthesizeCli, FitRecoversOrdersFromSimulatedTrajectoryAndGainsDropIn) {
  const auto dir = scratch("fit_end_to_end");
  write(dir / "truth.yaml", base_case(""));
  const CommandRun sim = run_qcd("simulate " + (dir / "truth.yaml").string() + " --out " + (dir / "sim").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  write(dir / "fit.yaml", base_case("fit:\n  free: []\n  orders: {free: true}\n  states: [z, z_dot, psi, psi_dot]\n"
                                    "  max_iterations: 30\n  function_tolerance: 1.0e-14\n",
                                    0.5, 0.5));
  const CommandRun fit = run_qcd("synthesize " + (dir / "fit.yaml").string() + " --out " + (dir / "out").string() +
                                 " --fit " + (dir / "sim" / "trajectory.csv").string());
  ASSERT_EQ(fit.status, 0) << fit.output;
  const auto j = nlohmann::json::parse(read(dir / "out" / "fit.json"));
  const double a = j["parameters"]["a"]["value"], b = j["parameters"]["b"]["value"];
  std::printf("fit from trajectory.csv: a = %.6f, b = %.6f\n", a, b);
  // trajectory.csv holds %.17g values: the fit is exact up to the optimiser's tolerance.
  EXPECT_NEAR(a, 0.8, 0.008);
  EXPECT_NEAR(b, 0.65, 0.0065);
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "report.md"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "index.html"));

  // gains.yaml is the controller file (SPEC §14): a case flying it has the fitted orders and the case's law.
  const qcd::app::ControllerFile file = qcd::app::read_controller_file((dir / "out" / "gains.yaml").string());
  const std::string flown = "vehicle: paper\nduration: 1.0\ncontroller: out/gains.yaml\ntrajectory: {type: step}\n";
  std::ofstream(dir / "flown.yaml") << flown;
  const qcd::app::Case c = qcd::app::load_case((dir / "flown.yaml").string());
  ASSERT_TRUE(c.closed_loop.has_value());
  std::string why;
  EXPECT_TRUE(qcd::app::same_controller(file, *c.closed_loop->file, &why)) << why;
  const auto& gains = file.config.gains;
  for (int ch = 0; ch < qcd::kChannelCount; ++ch) {
    const auto& x = c.closed_loop->controller.gains[std::size_t(ch)];
    const auto& y = gains[std::size_t(ch)];
    EXPECT_EQ(x.kp, y.kp);
    EXPECT_EQ(x.kf, y.kf);
    EXPECT_EQ(x.lambda, y.lambda);
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.b, y.b);
  }
  EXPECT_NEAR(gains[0].a, a, 1e-12);
}

// Issue 20: the scenarios' runs are items of the one parallel loop, so one
// and two threads give the same synthesis bit for bit (two scenarios: the
// small case and a +15 % mass twin).
TEST(SynthesizeCli, OneOrTwoThreadsGiveTheSameGainsAndIterates) {
  const std::string dir = qcd::testing::fresh_dir("synthesize_threads");
  std::string base = qcd::testing::slurp(std::string(QCD_SOURCE_DIR) + "/tests/app/cases/synthesis_small.yaml");
  base.replace(base.find("  - name: climb_and_turn\n"), 25, "  - name: climb_and_turn\n  - name: heavy\n    mass_scale: 1.15\n");
  std::string gains[2], json_text[2];
  for (int t = 1; t <= 2; ++t) {
    std::string text = base;
    text.replace(text.find("synthesis:\n"), 11, "synthesis:\n  threads: " + std::to_string(t) + "\n");
    const std::string c = dir + "/case.yaml", out = dir + "/t" + std::to_string(t);
    std::ofstream(c) << text;
    const CommandRun r = run_qcd("synthesize " + c + " --out " + out);
    ASSERT_EQ(r.status, 0) << r.output;
    gains[t - 1] = qcd::testing::slurp(out + "/gains.yaml");
    nlohmann::json j = nlohmann::json::parse(qcd::testing::slurp(out + "/synthesis.json"));
    ASSERT_EQ(j["scenarios"].size(), 2u);
    // Wall-clock fields (the run's and each iteration's) are the only timing.
    const std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& v) {
      if (v.is_object()) {
        v.erase("seconds");
        for (auto& [k, x] : v.items()) strip(x);
      } else if (v.is_array()) {
        for (auto& x : v) strip(x);
      }
    };
    strip(j);
    json_text[t - 1] = j.dump();
  }
  EXPECT_EQ(gains[0], gains[1]);
  EXPECT_EQ(json_text[0], json_text[1]);
}

}  // namespace


namespace {

// A synthesis whose starting gains cannot be evaluated ran but has no usable
// result: exit 3, the reason on stderr and in synthesis.json, no gains file.
// The start diverges by SPEC §10's own rule (the 0.5 m climb step is beyond a
// 0.2 m position-error limit at the first control step), which simulate of
// the same case reports independently.
TEST(SynthesizeCli, AStartThatCannotBeEvaluatedExitsThreeWithNoGains) {
  const std::string dir = qcd::testing::fresh_dir("synthesize_no_result");
  std::string text = qcd::testing::slurp(std::string(QCD_SOURCE_DIR) + "/tests/app/cases/synthesis_small.yaml");
  text.replace(text.find("duration: 2.0\n"), 14, "duration: 2.0\nlimits: {position_error: 0.2}\n");
  std::ofstream(dir + "/case.yaml") << text;
  const CommandRun sim = run_qcd("simulate " + dir + "/case.yaml --no-plots --out " + dir + "/sim");
  ASSERT_EQ(sim.status, 0) << sim.output;
  const auto summary = nlohmann::json::parse(qcd::testing::slurp(dir + "/sim/summary.json"));
  ASSERT_EQ(summary["status"], "diverged");
  const CommandRun r = run_qcd("synthesize " + dir + "/case.yaml --out " + dir + "/out");
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_NE(r.output.find("qcd synthesize: " + dir + "/case.yaml: no usable result: the starting gains cannot be "
                          "evaluated (FAILURE: Residual and Jacobian evaluation failed.; scenario climb_and_turn "
                          "diverges at t = " +
                          qcd::app::exact_text(summary["diverged_at"].get<double>()) + " s with them)"),
            std::string::npos)
      << r.output;
  const auto j = nlohmann::json::parse(qcd::testing::slurp(dir + "/out/synthesis.json"));
  EXPECT_EQ(j["usable"], false);
  EXPECT_TRUE(j["initial_cost"].is_null());
  EXPECT_NE(j["no_result"].get<std::string>().find("cannot be evaluated"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/gains.yaml"));
}

}  // namespace

namespace {

// The same for a fit: a start that diverges (the 0.5 m climb beyond a 0.2 m
// position-error limit, SPEC §10) cannot be evaluated: exit 3, the reason in
// fit.json and on stderr, no gains file.
TEST(SynthesizeCli, AFitWhoseStartCannotBeEvaluatedExitsThreeWithNoGains) {
  const auto dir = scratch("fit_no_result");
  write(dir / "truth.yaml", base_case(""));
  const CommandRun sim = run_qcd("simulate " + (dir / "truth.yaml").string() + " --no-plots --out " + (dir / "sim").string());
  ASSERT_EQ(sim.status, 0) << sim.output;
  std::string text = base_case("fit:\n  free: []\n  orders: {free: true}\n  states: [z, z_dot, psi, psi_dot]\n", 0.5, 0.5);
  text.replace(text.find("duration: 2.0\n"), 14, "duration: 2.0\nlimits: {position_error: 0.2}\n");
  write(dir / "fit.yaml", text);
  const CommandRun fit = run_qcd("synthesize " + (dir / "fit.yaml").string() + " --out " + (dir / "out").string() +
                                 " --fit " + (dir / "sim" / "trajectory.csv").string());
  EXPECT_EQ(fit.status, 3) << fit.output;
  EXPECT_NE(fit.output.find("qcd synthesize --fit: " + (dir / "fit.yaml").string() +
                            ": no usable result: the starting gains cannot be evaluated ("),
            std::string::npos)
      << fit.output;
  const auto j = nlohmann::json::parse(read(dir / "out" / "fit.json"));
  EXPECT_EQ(j["usable"], false);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "gains.yaml"));
}

}  // namespace
