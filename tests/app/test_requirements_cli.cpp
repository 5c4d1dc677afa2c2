// Requirements in case files (issue 16, SPEC §11) through `qcd simulate`:
// the robustness reported in summary.json against the same formulas
// evaluated by hand on the written trajectory.csv, a diverged run's
// requirements, and malformed requirements naming file, key and column.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/csv.hpp"
#include "tests/support/run_qcd.hpp"
#include "tests/support/files.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;
using qcd::testing::CommandRun;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

std::string scratch(const std::string& name) { return qcd::testing::fresh_dir("requirements_" + name); }

const std::string kCase = std::string(QCD_SOURCE_DIR) + "/tests/app/cases/requirements_smc_bs.yaml";

TEST(RequirementsCli, RobustnessEqualsTheFormulasEvaluatedOnTheTrajectory) {
  const std::string dir = scratch("ok");
  const CommandRun r = run_qcd("simulate " + kCase + " --out " + dir + " --no-plots");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir + "/summary.json"))["requirements"];
  const CsvTable t = read_csv(dir + "/trajectory.csv");
  const auto col = [&](const std::string& n) { return t.column(n); };
  const std::vector<double> time = col("t"), x = col("x"), z = col("z"), x_ref = col("x_ref"), z_ref = col("z_ref"),
                            phi = col("phi"), theta = col("theta"), xe = col("x_err"), ye = col("y_err"), ze = col("z_err");
  const std::size_t n = time.size();
  // settle(s, 2 %, 8 s) = max over t_k <= 8 of min over j >= k of 0.02·|ref_end − s_0| − |s_j − ref_end|
  auto settle = [&](const std::vector<double>& s, const std::vector<double>& ref) {
    const double band = 0.02 * std::abs(ref.back() - s.front());
    double best = -INFINITY, suffix = INFINITY;
    std::vector<double> tail(n);
    for (std::size_t k = n; k-- > 0;) {
      suffix = std::min(suffix, band - std::abs(s[k] - ref.back()));
      tail[k] = suffix;
    }
    for (std::size_t k = 0; k < n && time[k] <= 8.0 + 1e-9; ++k) best = std::max(best, tail[k]);
    return best;
  };
  double tilt = INFINITY, near = INFINITY;
  for (std::size_t k = 0; k < n; ++k) {
    tilt = std::min(tilt, 35.0 * std::numbers::pi / 180.0 - std::acos(std::cos(phi[k]) * std::cos(theta[k])));
    if (time[k] >= 10.0 - 1e-9) near = std::min(near, 0.05 - std::sqrt(xe[k] * xe[k] + ye[k] * ye[k] + ze[k] * ze[k]));
  }
  // trajectory.csv holds %.17g values: the same doubles, so the same robustness to rounding
  EXPECT_NEAR(j["settle_x"]["robustness"].get<double>(), settle(x, x_ref), 1e-12);
  EXPECT_NEAR(j["settle_z"]["robustness"].get<double>(), settle(z, z_ref), 1e-12);
  EXPECT_NEAR(j["tilt"]["robustness"].get<double>(), tilt, 1e-12);
  EXPECT_NEAR(j["near"]["robustness"].get<double>(), near, 1e-12);
  EXPECT_EQ(j["settle_x"]["satisfied"], settle(x, x_ref) > 0);
  EXPECT_EQ(j["tilt"]["satisfied"], tilt > 0);
  EXPECT_NE(r.output.find("requirement settle_x (settle(x, 2 %, 8 s)): robustness"), std::string::npos) << r.output;
}

std::string with(const std::string& replace_from, const std::string& replacement) {
  std::string text = slurp(kCase);
  const auto at = text.find(replace_from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, replace_from.size(), replacement);
  return text;
}

// SPEC §11: a run that diverges has robustness −inf for what it had not met.
TEST(RequirementsCli, ADivergedRunViolatesEveryRequirement) {
  const std::string dir = scratch("diverged");
  std::ofstream(dir + "/case.yaml") << with("external_scale: 0", "external_scale: 1");
  const CommandRun r = run_qcd("simulate " + dir + "/case.yaml --out " + dir + "/out --no-plots");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto s = nlohmann::json::parse(slurp(dir + "/out/summary.json"));
  ASSERT_EQ(s["status"], "diverged");  // dx = 18 m/s² at s_en = 1: the flyaway of the seed's SMC-BS
  for (const char* name : {"settle_x", "settle_z", "tilt", "near"}) {
    EXPECT_TRUE(s["requirements"][name]["robustness"].is_null()) << name;
    EXPECT_EQ(s["requirements"][name]["robustness_text"], "-inf") << name;
    EXPECT_EQ(s["requirements"][name]["satisfied"], false) << name;
  }
}

struct BadRequirement {
  const char* from;
  const char* to;
  const char* message;
};

TEST(RequirementsCli, MalformedRequirementsExitTwoNamingKeyAndColumn) {
  const BadRequirement cases[] = {
      {"formula: \"always (tilt <= 35 deg)\"", "formula: \"always (tlt <= 35 deg)\"",
       "key 'requirements[2].formula': column 9 of 'always (tlt <= 35 deg)': unknown signal 'tlt'"},
      {"formula: \"always[10, 15] pos_err <= 0.05\"", "formula: \"always[15, 10] pos_err <= 0.05\"",
       "key 'requirements[3].formula': column 8 of 'always[15, 10] pos_err <= 0.05': an interval [a, b] with b >= a"},
      {"formula: \"always (tilt <= 35 deg)\"", "formula: \"always (envelope >= 0)\"",
       "unknown signal 'envelope'"},  // no bound section, so no X
      {"name: settle_z", "name: settle_x", "key 'requirements[1].name': expected a name no other requirement has"},
      {"formula: \"settle(z, 2 %, 8 s)\"", "formul: \"settle(z, 2 %, 8 s)\"", "unknown key 'requirements[1].formul' (did you mean 'formula'?)"},
  };
  for (const auto& c : cases) {
    const std::string dir = scratch("bad");
    std::ofstream(dir + "/case.yaml") << with(c.from, c.to);
    const CommandRun r = run_qcd("simulate " + dir + "/case.yaml --out " + dir + "/out --no-plots");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("case.yaml:"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/out/summary.json")) << "no output on bad input";
  }
}

}  // namespace
}  // namespace qcd::app
