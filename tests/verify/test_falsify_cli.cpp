// `qcd falsify` (issue 16): the demo case's counterexamples, a case whose
// requirements hold, determinism of falsification.json, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::edited_copy;
using qcd::testing::slurp;

const std::string kSource = QCD_SOURCE_DIR;


/// falsification.json without its wall-clock field.
std::string without_seconds(const std::string& text) {
  json j = json::parse(text);
  j.erase("seconds");
  return j.dump(1);
}

TEST(FalsifyCli, DemoCaseFindsTheSettleCounterexample) {
  const std::string dir = fresh_dir("falsify_demo");
  // The shipped demo with a smaller screen and no descents (ctest's budget).
  const std::string c = edited_copy(kSource + "/cases/falsify/paper_pfoid.yaml",
                                {{"screen: 32", "screen: 6"}, {"starts: 1", "starts: 0"}}, dir + "/case.yaml");
  const auto r = run_qcd("falsify " + c + " --out " + dir + "/out");
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(slurp(dir + "/out/falsification.json"));
  for (const char* key : {"requirements", "simulations", "seconds", "partial"}) EXPECT_TRUE(j.contains(key)) << key;
  const json& x = j["requirements"]["settle_x"];
  EXPECT_TRUE(x["counterexample"].get<bool>());
  EXPECT_TRUE(x["worst_robustness"].is_null() || x["worst_robustness"].get<double>() < 0.0);
  for (const char* key : {"m", "T_m", "s_en"}) EXPECT_TRUE(x["point"].contains(key)) << key;
  // The envelope requirement is added from bound.states.
  EXPECT_TRUE(j["requirements"].contains("envelope"));
  const std::string traj = dir + "/out/" + x["trajectory"].get<std::string>();
  ASSERT_TRUE(fs::exists(traj));
  EXPECT_EQ(slurp(traj).rfind("t,phi,phi_dot,theta", 0), 0u);
  EXPECT_EQ(j["simulations"].get<long>(), 7);  // the centre and 6 Sobol points
  EXPECT_NE(r.output.find("COUNTEREXAMPLE"), std::string::npos) << r.output;
  EXPECT_NE(slurp(dir + "/out/index.html").find("Verdict:"), std::string::npos);
}

TEST(FalsifyCli, RequirementsThatHoldGiveNoCounterexample) {
  const std::string dir = fresh_dir("falsify_gentle");
  const auto r = run_qcd("falsify " + kSource + "/tests/verify/cases/falsify_gentle.yaml --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(slurp(dir + "/falsification.json"));
  ASSERT_EQ(j["requirements"].size(), 3u);
  for (const auto& [name, q] : j["requirements"].items()) {
    EXPECT_FALSE(q["counterexample"].get<bool>()) << name;
    EXPECT_GT(q["worst_robustness"].get<double>(), 0.0) << name;
    EXPECT_TRUE(q["trajectory"].is_null()) << name;
  }
  EXPECT_GT(j["jet_simulations"].get<long>(), 0);  // the descents ran
}

TEST(FalsifyCli, SameFileTwiceAndForOneOrTwoThreads) {
  const std::string dir = fresh_dir("falsify_determinism");
  const std::string base = kSource + "/tests/verify/cases/falsify_gentle.yaml";
  const std::string one = edited_copy(base, {{"threads: 2", "threads: 1"}}, dir + "/one.yaml");
  ASSERT_EQ(run_qcd("falsify " + base + " --no-plots --out " + dir + "/a").status, 0);
  ASSERT_EQ(run_qcd("falsify " + base + " --no-plots --out " + dir + "/b").status, 0);
  ASSERT_EQ(run_qcd("falsify " + one + " --no-plots --out " + dir + "/c").status, 0);
  const std::string a = without_seconds(slurp(dir + "/a/falsification.json"));
  EXPECT_EQ(a, without_seconds(slurp(dir + "/b/falsification.json")));
  // The inputs name the case file; everything else is the same.
  std::string c = without_seconds(slurp(dir + "/c/falsification.json"));
  c = std::regex_replace(c, std::regex(dir + "/one.yaml"), base);
  EXPECT_EQ(a, c);
}

/// Whether each searched dimension of a falsification.json is differentiable, by name.
std::map<std::string, bool> differentiable_dimensions(const json& j) {
  std::map<std::string, bool> out;
  for (const auto& d : j["space"]) out[d["name"].get<std::string>()] = d["differentiable"].get<bool>();
  return out;
}

/// The gentle case with `disturbances` and extra `space` lines, a 4-point screen and 8 simulations.
std::string short_variant(const std::string& dir, const std::string& disturbances, const std::string& space) {
  return edited_copy(kSource + "/tests/verify/cases/falsify_gentle.yaml",
                 {{"disturbances: {aero_amplitude: 0, sensor_amplitude: 0, external_scale: 0, seed: 1}", disturbances},
                  {"    m: {relative: 0.02}\n", "    m: {relative: 0.02}\n" + space},
                  {"screen: 6", "screen: 4"},
                  {"budget: {simulations: 20, seconds: 120}", "budget: {simulations: 8, seconds: 120}"}},
                 dir + "/case.yaml");
}

TEST(FalsifyCli, GustHeadingAndPeakAreSearched) {
  const std::string dir = fresh_dir("falsify_gust");
  const std::string c = short_variant(
      dir,
      "disturbances: {aero_amplitude: 0, sensor_amplitude: 0, external_scale: 0, seed: 1,\n"
      "               gust: {enabled: true, peak: 2.0, start: 9.0, ramp: 1.0, direction: [1, 0, 0], drag: 0.3}}",
      "    wind: [0, 3]\n    gust_heading: [0, 360]\n");
  const auto r = run_qcd("falsify " + c + " --no-plots --out " + dir + "/out");
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(slurp(dir + "/out/falsification.json"));
  const std::map<std::string, bool> differentiable = differentiable_dimensions(j);
  EXPECT_TRUE(differentiable.at("wind"));
  EXPECT_FALSE(differentiable.at("gust_heading"));  // searched by the screen only
  for (const auto& [name, q] : j["requirements"].items()) {
    EXPECT_TRUE(q["point"].contains("gust_heading")) << name;
    const double heading = q["point"]["gust_heading"].get<double>();
    EXPECT_GE(heading, 0.0);
    EXPECT_LE(heading, 360.0);
  }
}

TEST(FalsifyCli, PhasesOfThePeriodicTermsAreSearched) {
  // The external and aerodynamic terms on, their phases searched over a
  // full turn each; both are differentiable dimensions (SPEC §11 as built).
  const std::string dir = fresh_dir("falsify_phases");
  const std::string c = short_variant(
      dir, "disturbances: {aero_amplitude: 0.5, sensor_amplitude: 0, external_scale: 0.05, seed: 1,\n"
           "               external_phase: 1.0}",
      "    ext_phase: [0, 6.283]\n    aero_phase: [0, 6.283]\n");
  const auto r = run_qcd("falsify " + c + " --no-plots --out " + dir + "/out");
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(slurp(dir + "/out/falsification.json"));
  const std::map<std::string, bool> differentiable = differentiable_dimensions(j);
  EXPECT_TRUE(differentiable.at("ext_phase"));
  EXPECT_TRUE(differentiable.at("aero_phase"));
  for (const auto& [name, q] : j["requirements"].items())
    for (const char* p : {"ext_phase", "aero_phase"}) {
      ASSERT_TRUE(q["point"].contains(p)) << name;
      EXPECT_GE(q["point"][p].get<double>(), 0.0);
      EXPECT_LE(q["point"][p].get<double>(), 6.283);
    }
}

struct BadCase {
  const char* name;
  std::vector<std::pair<std::string, std::string>> edits;
  const char* message;
};

TEST(FalsifyCli, BadInputExitsTwoNamingTheProblem) {
  const std::string base = kSource + "/tests/verify/cases/falsify_gentle.yaml";
  const std::vector<BadCase> cases = {
      {"unknown_signal", {{"settle(x, 2 %, 8 s)", "settle(xx, 2 %, 8 s)"}}, "column 8"},
      {"malformed", {{"always[10, 12] pos_err <= 0.05", "always[10, 12] pos_err <="}}, "requirements[2].formula"},
      {"inverted_interval", {{"always[10, 12]", "always[12, 10]"}}, "requirements[2].formula"},
      {"inverted_box", {{"x: [-0.02, 0.02]", "x: [0.02, -0.02]"}}, "lower <= upper"},
      {"unknown_dimension", {{"m: {relative: 0.02}", "mass: {relative: 0.02}"}}, "a dimension among"},
      {"wind_without_gust", {{"m: {relative: 0.02}", "wind: [0, 3]"}}, "a case with a gust"},
      {"negative_lag", {{"m: {relative: 0.02}", "T_m: [-0.01, 0.02]"}}, "lower >= 0"},
      {"empty_space", {{"    m: {relative: 0.02}\n    initial: {x: [-0.02, 0.02]}\n", "    {}\n"}}, "space"},
  };
  for (const auto& bc : cases) {
    const std::string dir = fresh_dir(std::string("falsify_bad_") + bc.name);
    const std::string c = edited_copy(base, bc.edits, dir + "/case.yaml");
    const auto r = run_qcd("falsify " + c + " --out " + dir + "/out");
    EXPECT_EQ(r.status, 2) << bc.name << ": " << r.output;
    EXPECT_NE(r.output.find(bc.message), std::string::npos) << bc.name << ": " << r.output;
    EXPECT_NE(r.output.find("case.yaml"), std::string::npos) << bc.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir + "/out/falsification.json")) << bc.name;
  }
}

// Under `mpirun -np 2` the screen's points and the Ipopt descents are shared
// between the ranks; falsification.json is the one-process file apart from
// its wall clock — with a budget the descents spend (a descent that could
// have met it is run again from its true start) and with one they do not.
TEST(FalsifyCli, TwoMpiRanksWriteTheFileOfOneProcess) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const std::string dir = fresh_dir("falsify_mpi");
  for (const std::string budget : {"20", "400"}) {
    SCOPED_TRACE(budget);
    const std::string c = edited_copy(kSource + "/tests/verify/cases/falsify_gentle.yaml",
                                      {{"starts: 1", "starts: 2"}, {"simulations: 20", "simulations: " + budget}},
                                      dir + "/case" + budget + ".yaml");
    const auto one = run_qcd("falsify " + c + " --no-plots --out " + dir + "/one" + budget);
    ASSERT_EQ(one.status, 0) << one.output;
    const auto two = qcd::testing::run_qcd_mpi(2, "falsify " + c + " --no-plots --out " + dir + "/two" + budget);
    ASSERT_EQ(two.status, 0) << two.output;
    const std::string a = slurp(dir + "/one" + budget + "/falsification.json");
    EXPECT_EQ(without_seconds(a), without_seconds(slurp(dir + "/two" + budget + "/falsification.json")));
    const json j = json::parse(a);
    EXPECT_GT(j["jet_simulations"].get<long>(), 0);  // the descents ran
    if (budget == "400") {
      EXPECT_LT(j["simulations"].get<long>(), 400);  // and the budget did not bind
    }
  }
#endif
}

}  // namespace
