// `qcd simulate` streams (issue 19): memory does not grow with the run's
// duration, and what it writes is what the in-memory path computes.
//  - a 1-hour run at 1 kHz (3.6·10⁶ steps, the seed's trajectory 1 with the
//    gust) stays under 200 MB resident, read by wait4(2) from the process;
//  - on 15-s and 50-s runs (step, regulated and tracked channels) every
//    metric in summary.json equals run_closed_loop_case()'s — the in-memory
//    record fed to channel_metrics() — bit for bit, and trajectory.csv equals
//    format_csv() of that record byte for byte;
//  - --precision P writes P significant digits; a trajectory.csv the disk
//    cannot hold is refused before the run.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <fcntl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/csv.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

extern char** environ;

namespace qcd::app {
namespace {

namespace fs = std::filesystem;
using qcd::testing::edited_copy;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const std::string kCases = std::string(QCD_SOURCE_DIR) + "/cases/paper/";

struct Finished {
  int status = -1;
  long peak_rss_kb = 0;
};

/// Runs `qcd args…` (stdout and stderr to `log`) and reads its peak resident
/// set size from the kernel when it is reaped.
Finished run_measured(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> words{QCD_EXE};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&io, 1, 2);
  pid_t pid = 0;
  Finished f;
  if (posix_spawn(&pid, QCD_EXE, &io, nullptr, argv.data(), environ) != 0) return f;
  posix_spawn_file_actions_destroy(&io);
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) return f;
  f.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  f.peak_rss_kb = usage.ru_maxrss;  // Linux: kilobytes
  return f;
}

TEST(Streaming, OneHourAt1kHzStaysUnder200MegabytesResident) {
  const std::string dir = fresh_dir("streaming/hour");
  const std::string case_file = edited_copy(kCases + "t1_pfoid_smc_bs_wind_sen0p1.yaml",
                                            {{"duration: 15.0", "duration: 3600.0"}}, dir + "/hour.yaml");
  const Finished f = run_measured({"simulate", case_file, "--out", dir + "/out", "--every", "1000"}, dir + "/log.txt");
  ASSERT_EQ(f.status, 0) << slurp(dir + "/log.txt");
  EXPECT_GT(f.peak_rss_kb, 0);
  EXPECT_LT(f.peak_rss_kb, 200 * 1024) << "peak resident " << f.peak_rss_kb << " kB";
  std::printf("1-hour run: peak resident %.1f MB\n", f.peak_rss_kb / 1024.0);
  const nlohmann::json s = nlohmann::json::parse(slurp(dir + "/out/summary.json"));
  EXPECT_EQ(s["status"], "ok");
  EXPECT_EQ(s["steps"], 3'600'000);
  // Every 1000th of the 3 600 001 instants (t = 0 … 3600 s).
  EXPECT_EQ(s["trajectory_rows"], 3601);
  const CsvTable csv = read_csv(dir + "/out/trajectory.csv", {"t"});
  ASSERT_EQ(csv.rows.size(), 3601u);
  EXPECT_EQ(csv.rows.back()[0], 3600.0);
  EXPECT_EQ(csv.rows[1][0], 1.0);
  // Metrics exist for every channel (the run settles into the seed's limit cycle).
  for (const char* ch : {"x", "y", "z", "phi", "theta", "psi"}) EXPECT_TRUE(s["metrics"][ch]["rmse"].is_number()) << ch;
}

/// summary.json's metric `key` of channel `ch` against the in-memory value, bit for bit.
void expect_same(const nlohmann::json& m, const char* key, const std::optional<double>& v, const std::string& where) {
  if (!v) {
    EXPECT_TRUE(m[key].is_null()) << where << " " << key;
    return;
  }
  ASSERT_TRUE(m[key].is_number()) << where << " " << key;
  EXPECT_EQ(m[key].get<double>(), *v) << where << " " << key;
}

void expect_streamed_equals_in_memory(const std::string& name) {
  const std::string dir = fresh_dir("streaming/" + name);
  const auto r = run_qcd("simulate " + kCases + name + ".yaml --out " + dir + " --no-plots");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json s = nlohmann::json::parse(slurp(dir + "/summary.json"));
  const ClosedLoopOutcome mem = run_closed_loop_case(load_case(kCases + name + ".yaml"));
  ASSERT_EQ(mem.result.status, SimStatus::ok);
  int kinds[3] = {0, 0, 0};
  for (int ch = 0; ch < kChannelCount; ++ch) {
    const std::string where = name + " " + std::string(kChannelNames[ch]);
    const nlohmann::json& m = s["metrics"][std::string(kChannelNames[ch])];
    const ChannelMetrics& e = mem.metrics[ch];
    expect_same(m, "rise_time", e.rise_time, where);
    expect_same(m, "overshoot", e.overshoot, where);
    expect_same(m, "settling_time", e.settling_time, where);
    expect_same(m, "steady_state_error", e.steady_state_error, where);
    expect_same(m, "rmse", e.rmse, where);
    expect_same(m, "control_effort", e.control_effort, where);
    expect_same(m, "chattering", e.chattering, where);
    expect_same(m, "residual_oscillation", e.residual_oscillation, where);
    ++kinds[e.kind == ReferenceKind::step ? 0 : e.kind == ReferenceKind::regulation ? 1 : 2];
  }
  if (name.starts_with("t1")) {
    EXPECT_EQ(kinds[0], 3) << "x, y, z are steps";
    EXPECT_EQ(kinds[1], 3) << "phi, theta, psi are regulated";
  } else {
    EXPECT_GE(kinds[2], 3) << "the helix is tracked";
  }
  // trajectory.csv, streamed row by row, is the record's table.
  EXPECT_TRUE(slurp(dir + "/trajectory.csv") == format_csv(closed_loop_columns(), closed_loop_rows(mem.record)));
}

TEST(Streaming, MetricsEqualTheInMemoryPathBitForBitOnTrajectory1) {
  expect_streamed_equals_in_memory("t1_pfoid_smc_bs_wind_sen0p1");
}

TEST(Streaming, MetricsEqualTheInMemoryPathBitForBitOnTheHelix) {
  expect_streamed_equals_in_memory("t2_pfoid_smc_bs_wind_sen0p1");
}

TEST(Streaming, PrecisionWritesThatManySignificantDigits) {
  const std::string dir = fresh_dir("streaming/precision");
  const std::string c = kCases + "t1_smc_bs_nominal_sen0p1.yaml";
  ASSERT_EQ(run_qcd("simulate " + c + " --out " + dir + "/full --no-plots --every 50").status, 0);
  const auto r = run_qcd("simulate " + c + " --out " + dir + "/p6 --no-plots --every 50 --precision 6");
  ASSERT_EQ(r.status, 0) << r.output;
  const CsvTable full = read_csv(dir + "/full/trajectory.csv"), p6 = read_csv(dir + "/p6/trajectory.csv");
  ASSERT_EQ(full.rows.size(), p6.rows.size());
  ASSERT_EQ(full.rows.size(), 15000u / 50 + 1);
  for (std::size_t i = 0; i < full.rows.size(); ++i)
    for (std::size_t j = 0; j < full.rows[i].size(); ++j) {
      // %.6g rounds to 6 significant digits: relative error at most 5e-6.
      const double a = full.rows[i][j], b = p6.rows[i][j];
      ASSERT_LE(std::abs(a - b), 5e-6 * std::abs(a) + 1e-300) << "row " << i << " column " << j;
    }
  EXPECT_LT(slurp(dir + "/p6/trajectory.csv").size(), slurp(dir + "/full/trajectory.csv").size() / 2);
  // The metrics use every step at full precision, whatever the file holds.
  EXPECT_EQ(nlohmann::json::parse(slurp(dir + "/full/summary.json"))["metrics"],
            nlohmann::json::parse(slurp(dir + "/p6/summary.json"))["metrics"]);
  const auto bad = run_qcd("simulate " + c + " --out " + dir + "/p0 --precision 0");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--precision"), std::string::npos) << bad.output;
}

TEST(Streaming, ATrajectoryTheDiskCannotHoldIsRefusedBeforeTheRun) {
  const std::string dir = fresh_dir("streaming/disk");
  const fs::space_info space = fs::space(dir);
  // 49 columns of up to 24 characters per row at 17 digits: ask for twice
  // what is free, within the longest run a case may ask for.
  const double fits = double(space.available) / (49.0 * 24.0);
  const double steps = std::min(2.0 * fits, double(kMaxStreamedSteps));
  if (steps < 1.2 * fits)
    GTEST_SKIP() << "the scratch disk has " << space.available / 1e9 << " GB free: more than the longest run writes";
  const double duration = std::ceil(steps) * 1e-3;
  const std::string case_file = edited_copy(kCases + "t1_smc_bs_nominal_sen0p1.yaml",
                                            {{"duration: 15.0", "duration: " + std::to_string(duration)}},
                                            dir + "/huge.yaml");
  const auto r = run_qcd("simulate " + case_file + " --out " + dir + "/out --no-plots");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("trajectory.csv"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--every"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/out/trajectory.csv"));
  EXPECT_FALSE(fs::exists(dir + "/out/trajectory.csv.partial"));
  EXPECT_FALSE(fs::exists(dir + "/out/summary.json"));
}

TEST(Streaming, CommandsThatHoldARunInMemoryRefuseOneTooLongForIt) {
  const std::string dir = fresh_dir("streaming/in_memory");
  // 5·10⁶ steps: streamed by `qcd simulate`, about 10 GB held whole.
  const std::string open_loop = dir + "/long.yaml";
  std::ofstream(open_loop) << "vehicle: paper\nduration: 5000\ninputs: {constant: [10.976, 0, 0, 0]}\n";
  for (const char* command : {"certify", "falsify"}) {
    const auto r = run_qcd(std::string(command) + " " + open_loop + " --out " + dir + "/" + command);
    EXPECT_EQ(r.status, 2) << command << ": " << r.output;
    EXPECT_NE(r.output.find("long.yaml:2:11: key 'duration': expected at most 2000000 control steps"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("`qcd simulate` streams"), std::string::npos) << r.output;
  }
  // Requirements are evaluated over the whole run, so simulate holds it too.
  const std::string with_requirements =
      edited_copy(std::string(QCD_SOURCE_DIR) + "/tests/app/cases/requirements_smc_bs.yaml",
                  {{"duration: 15.0", "duration: 5000.0"}}, dir + "/requirements.yaml");
  const auto r = run_qcd("simulate " + with_requirements + " --out " + dir + "/req --no-plots");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("(with `requirements`): expected at most 2000000 control steps"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/req/trajectory.csv"));
}

}  // namespace
}  // namespace qcd::app
