// `qcd montecarlo` (issue 20) through the real binary:
//  - on a case whose failure probability is known in closed form (the
//    initial height uniform on [0, 1] m, the requirement z(0) <= 0.3 m:
//    P(fail) = 0.7) the estimate lands in its Clopper–Pearson interval — with
//    Sobol points within 1/N of 0.7, with pseudo-random draws within 4σ;
//  - runs.csv has a row per run, its robustness the closed form 0.3 − z₀;
//  - 1 and 2 threads, and a second run, give byte-identical files;
//  - bad input (no falsification space, --runs 0) exits 2.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "app/csv.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const std::string kCase = std::string(QCD_SOURCE_DIR) + "/tests/app/cases/montecarlo_threshold.yaml";

nlohmann::json campaign(const std::string& dir, const std::string& args) {
  const auto r = run_qcd("montecarlo " + kCase + " --out " + dir + " --no-plots " + args);
  EXPECT_EQ(r.status, 0) << r.output;
  return nlohmann::json::parse(slurp(dir + "/montecarlo.json"));
}

TEST(MonteCarlo, AKnownFailureProbabilityLandsInItsInterval) {
  const std::string dir = fresh_dir("montecarlo/known");
  for (const auto& [sampling, n] : {std::pair<std::string, int>{"sobol", 200}, {"random", 400}}) {
    SCOPED_TRACE(sampling);
    const nlohmann::json j = campaign(dir + "/" + sampling, "--runs " + std::to_string(n) + " --sampling " + sampling);
    const nlohmann::json& q = j["requirements"]["low_start"];
    EXPECT_EQ(q["runs"].get<int>(), n);
    const double p = q["probability"], lo = q["ci95"][0], hi = q["ci95"][1];
    EXPECT_LE(lo, 0.7);
    EXPECT_GE(hi, 0.7);
    if (sampling == "sobol") EXPECT_NEAR(p, 0.7, 1.0 / n);
    else EXPECT_NEAR(p, 0.7, 4.0 * std::sqrt(0.7 * 0.3 / n));
    // Each run's robustness is the closed form 0.3 − z₀.
    EXPECT_EQ(read_text_csv(dir + "/" + sampling + "/runs.csv").rows.size(), std::size_t(n));
  }
}

TEST(MonteCarlo, RunsCsvHoldsEveryRunWithItsClosedFormRobustness) {
  const std::string dir = fresh_dir("montecarlo/rows");
  campaign(dir, "--runs 50");
  const TextCsv t = read_text_csv(dir + "/runs.csv");
  ASSERT_EQ(t.rows.size(), 50u);
  const std::size_t z0 = t.column_index("x0.z"), rob = t.column_index("low_start_robustness"),
                    status = t.column_index("status");
  for (const auto& row : t.rows) {
    EXPECT_EQ(row.fields[status], "ok");
    EXPECT_NEAR(std::stod(row.fields[rob]), 0.3 - std::stod(row.fields[z0]), 1e-12);
  }
}

TEST(MonteCarlo, OneOrTwoThreadsAndTwoRunsGiveTheSameFiles) {
  const std::string dir = fresh_dir("montecarlo/determinism");
  campaign(dir + "/one", "--runs 60 --threads 1");
  campaign(dir + "/two", "--runs 60 --threads 2");
  campaign(dir + "/again", "--runs 60 --threads 2");
  EXPECT_EQ(slurp(dir + "/one/runs.csv"), slurp(dir + "/two/runs.csv"));
  EXPECT_EQ(slurp(dir + "/two/runs.csv"), slurp(dir + "/again/runs.csv"));
  nlohmann::json a = nlohmann::json::parse(slurp(dir + "/one/montecarlo.json")),
                 b = nlohmann::json::parse(slurp(dir + "/two/montecarlo.json"));
  EXPECT_EQ(a, b);
}

TEST(MonteCarlo, BadInputExitsTwoNamingTheProblem) {
  const std::string dir = fresh_dir("montecarlo/bad");
  const auto zero = run_qcd("montecarlo " + kCase + " --out " + dir + "/zero --runs 0");
  EXPECT_EQ(zero.status, 2) << zero.output;
  EXPECT_NE(zero.output.find("--runs"), std::string::npos) << zero.output;
  const std::string no_space = qcd::testing::edited_copy(kCase, {{"falsification:\n  space:\n    initial: {z: [0, 1]}\n  envelope: false\n  seed: 7\n  threads: 2\n", ""}},
                                                         dir + "/no_space.yaml");
  const auto r = run_qcd("montecarlo " + no_space + " --out " + dir + "/out --runs 5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("falsification"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/montecarlo.json"));
}

}  // namespace
}  // namespace qcd::app
