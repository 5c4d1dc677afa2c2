// `qcd montecarlo` (issue 20) through the real binary:
//  - on a case whose failure probability is known in closed form (the
//    initial height uniform on [0, 1] m, the requirement z(0) <= 0.3 m:
//    P(fail) = 0.7) the estimate lands in its Clopper–Pearson interval — with
//    Sobol points within 1/N of 0.7, with pseudo-random draws within 4σ;
//  - runs.csv has a row per run, its robustness the closed form 0.3 − z₀;
//  - 1 and 2 threads, and a second run, give byte-identical files;
//  - bad input (no falsification space, --runs 0) exits 2;
//  - under `mpirun -np 2` the files are byte-identical to one process's,
//    and a rank on another job, or one that fails, fails the job naming it.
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

// A space of one fixed point (s_en = 0.1, the case's own): every run is the
// case as `qcd simulate` flies it — the same SPEC §7 metrics (measured with
// the case's metric options: on a step the attitude band is 2 % of the
// largest translational step) and the same robustness, bit for bit.
TEST(MonteCarlo, AFixedPointFliesAsSimulateFliesIt) {
  const std::string dir = fresh_dir("montecarlo/fixed_point");
  const std::string c = qcd::testing::edited_copy(std::string(QCD_SOURCE_DIR) + "/cases/falsify/paper_pfoid.yaml",
                                                  {{"    m: {relative: 0.2}\n    T_m: [0, 0.03]\n    s_en: [0, 0.3]\n",
                                                    "    s_en: [0.1, 0.1]\n"}},
                                                  dir + "/case.yaml");
  const auto mc = run_qcd("montecarlo " + c + " --runs 2 --no-plots --out " + dir + "/mc");
  ASSERT_EQ(mc.status, 0) << mc.output;
  const auto sim = run_qcd("simulate " + c + " --no-plots --out " + dir + "/sim");
  ASSERT_EQ(sim.status, 0) << sim.output;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir + "/sim/summary.json"));
  const TextCsv t = read_text_csv(dir + "/mc/runs.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  int compared = 0;
  for (const auto& row : t.rows) {
    EXPECT_EQ(std::stod(row.fields[t.column_index("s_en")]), 0.1);
    for (const auto& [channel, metrics] : summary["metrics"].items())
      for (const char* metric : {"rmse", "overshoot", "settling_time", "rise_time", "steady_state_error"}) {
        SCOPED_TRACE(channel + "_" + metric);
        const std::string cell = row.fields[t.column_index(channel + "_" + metric)];
        if (metrics[metric].is_null()) {
          EXPECT_EQ(cell, "");
        } else {
          EXPECT_EQ(std::stod(cell), metrics[metric].get<double>());
          ++compared;
        }
      }
    for (const auto& [name, q] : summary["requirements"].items())
      EXPECT_EQ(std::stod(row.fields[t.column_index(name + "_robustness")]), q["robustness"].get<double>()) << name;
  }
  EXPECT_GT(compared, 40);
  EXPECT_EQ(summary["metrics"]["psi"]["settling_time"].get<double>(), 0.0);  // the 2 %-of-1 m band, not psi's own peak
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

#ifdef QCD_MPIEXEC
using qcd::testing::run_qcd_mpi;
#endif

TEST(MonteCarloMpi, TwoRanksWriteTheFilesOfOneProcess) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const std::string dir = fresh_dir("montecarlo/mpi");
  campaign(dir + "/one", "--runs 60 --threads 2");
  for (const std::string threads : {"1", "2"}) {
    SCOPED_TRACE(threads);
    const std::string out = dir + "/ranks2_threads" + threads;
    const auto r = run_qcd_mpi(2, "montecarlo " + kCase + " --out " + out + " --no-plots --runs 60 --threads " + threads);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(slurp(dir + "/one/runs.csv"), slurp(out + "/runs.csv"));
    EXPECT_EQ(slurp(dir + "/one/montecarlo.json"), slurp(out + "/montecarlo.json"));
    // Rank 0 alone speaks and writes: one verdict line, no second copy.
    EXPECT_EQ(r.output.find("runs flown"), r.output.rfind("runs flown")) << r.output;
  }
#endif
}

// MPMD launch: rank 1 runs another job (41 runs) — rank 0 names it, exits
// non-zero, and writes no montecarlo.json; rank 1 with a case file it cannot
// read (a node without the file) ends the job at once, named by MPI_Abort.
TEST(MonteCarloMpi, ARankOnAnotherJobOrFailingFailsTheJobNamingIt) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const std::string dir = fresh_dir("montecarlo/mpi_fail");
  const std::string job = std::string(QCD_EXE) + " montecarlo " + kCase + " --no-plots --out " + dir + "/out --runs ";
  const std::string mpmd = qcd::testing::mpirun(1) + job + "40 : -np 1 ";
  for (const auto& [other, says] : {std::pair<std::string, std::string>{job + "41", "rank 1 runs a different job"},
                                    {std::string(QCD_EXE) + " montecarlo " + dir + "/absent.yaml --out " + dir + "/o --runs 40",
                                     "rank 1"}}) {
    SCOPED_TRACE(says);
    std::filesystem::remove_all(dir + "/out");
    const auto [status, output] = qcd::testing::run_shell(mpmd + other);
    EXPECT_NE(status, 0) << output;
    EXPECT_NE(output.find(says), std::string::npos) << output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/out/montecarlo.json")) << output;
  }
#endif
}

// SIGTERM to rank 1 alone (what a node's scheduler may do): rank 1 stops
// taking runs, rank 0 learns it at rank 1's next chunk and ends the loop on
// both; the campaign is written with every finished run of both ranks and
// marked partial, exit 0, within seconds.
TEST(MonteCarloMpi, SigtermOnOneRankEndsTheJobWithThePartialCampaignMerged) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const std::string dir = fresh_dir("montecarlo/mpi_sigterm");
  const std::string demo = std::string(QCD_SOURCE_DIR) + "/cases/falsify/paper_pfoid.yaml";
  const std::string script =
      qcd::testing::mpirun(2) + QCD_EXE + " montecarlo " + demo + " --runs 400 --threads 1 --no-plots --out " + dir +
      "/out > " + dir + "/log 2>&1 & P=$!; R=; for i in $(seq 200); do sleep 0.02; "
      "for p in $(pgrep -f '" + dir + "/out'); do tr '\\0' '\\n' < /proc/$p/environ 2>/dev/null | "
      "grep -qx OMPI_COMM_WORLD_RANK=1 && R=$p; done; [ -n \"$R\" ] && break; done; sleep 1.5; "
      "kill -TERM $R; wait $P; echo status=$?";
  const auto r = qcd::testing::run_shell(script);
  EXPECT_NE(r.output.find("status=0"), std::string::npos) << r.output << slurp(dir + "/log");
  const nlohmann::json j = nlohmann::json::parse(slurp(dir + "/out/montecarlo.json"));
  EXPECT_TRUE(j["partial"].get<bool>());
  const TextCsv t = read_text_csv(dir + "/out/runs.csv");
  const std::size_t status = t.column_index("status");
  long flown = 0;
  for (const auto& row : t.rows) flown += row.fields[status] != "not_run";
  EXPECT_GT(flown, 0);
  EXPECT_LT(flown, 400);
  EXPECT_NE(slurp(dir + "/out/runs.csv").find("# PARTIAL"), std::string::npos);
#endif
}

}  // namespace
}  // namespace qcd::app
