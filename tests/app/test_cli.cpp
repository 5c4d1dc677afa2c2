// The command line (issue 19's first items): --version, an unknown command
// that names itself and the list, and outputs that cannot be written: one
// message naming the path, exit 2, before any work and with nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <iterator>
#include <vector>
#include <cmath>
#include <filesystem>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/controller_file.hpp"
#include "reports/closed_loop_plots.hpp"
#include "reports/gnuplot.hpp"
#include "app/yaml_reader.hpp"

#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;

const std::string kCase = std::string(QCD_SOURCE_DIR) + "/cases/paper/t1_smc_bs_nominal_sen0p1.yaml";

// SPEC §14: the controller file a synthesis writes (DIR/gains.yaml) is the
// whole controller. A case flying it (`controller: synth/gains.yaml`, relative
// to the case) gives the synthesis's own "after" run of the scenario bit for
// bit (its metrics in synthesis.json, written by another code path: the
// synthesis's evaluation, not simulate); it reads back to the law the
// synthesis flew (every field); a file without one of its keys, a missing
// file and a gains file where gains are expected exit 2 naming the key.
TEST(Cli, AControllerFileIsTheWholeController) {
  const std::string dir = fresh_dir("cli_controller_file");
  const std::string small = std::string(QCD_SOURCE_DIR) + "/tests/app/cases/synthesis_small.yaml";
  const auto synth = run_qcd("synthesize " + small + " --out " + dir + "/synth");
  ASSERT_EQ(synth.status, 0) << synth.output;
  const std::string gains = qcd::testing::slurp(dir + "/synth/gains.yaml");
  const std::string text = qcd::testing::slurp(small);
  const std::size_t from = text.find("controller:\n"), to = text.find("trajectory:");
  ASSERT_NE(from, std::string::npos);
  // The case without its dt_ctrl and controller section, flying the file instead.
  std::string flown = text.substr(0, from) + "controller: synth/gains.yaml\n" + text.substr(to);
  flown.erase(flown.find("dt_ctrl: 0.002\n"), 15);
  std::ofstream(dir + "/flown.yaml") << flown;
  const auto r = run_qcd("simulate " + dir + "/flown.yaml --no-plots --out " + dir + "/flown");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = nlohmann::json::parse(qcd::testing::slurp(dir + "/flown/summary.json"));
  const auto synthesis = nlohmann::json::parse(qcd::testing::slurp(dir + "/synth/synthesis.json"));
  ASSERT_EQ(synthesis["scenarios"].size(), 1u);
  const auto& after = synthesis["scenarios"][0]["after"];
  EXPECT_EQ(summary["status"], after["status"]);
  for (const auto& [channel, m] : after["metrics"].items())
    for (const auto& [metric, v] : m.items())
      EXPECT_EQ(summary["metrics"][channel][metric], v) << channel << "." << metric;  // bit for bit (JSON round trip)
  // The law in the file is the synthesis's: the case's settings with the synthesised gains.
  const qcd::app::ControllerFile file = qcd::app::read_controller_file(dir + "/synth/gains.yaml");
  const qcd::app::Case original = qcd::app::load_case(small);
  EXPECT_EQ(file.dt_ctrl, original.sim.dt_ctrl);
  EXPECT_EQ(file.config.switching, qcd::Switching::tanh);
  EXPECT_EQ(file.config.boundary_layer, 1.0);
  EXPECT_EQ(file.config.gains[qcd::kChPhi].kp, 9.0);
  EXPECT_EQ(file.config.gains[qcd::kChX].kf, 0.5);  // kf = kd of the `all` entry
  EXPECT_NE(file.config.gains[qcd::kChZ].kp, original.closed_loop->controller.gains[qcd::kChZ].kp);  // moved
  std::string why;
  EXPECT_TRUE(qcd::app::same_controller(file, qcd::app::parse_controller_file(
                                                  qcd::app::controller_file_yaml(file, "again"), "again.yaml"), &why))
      << why;
  // A key removed: refused, naming it, the file and its line.
  for (const std::string key : {"thrust_floor", "dt_ctrl", "filter_omega"}) {
    std::string cut = gains;
    const std::size_t at = cut.find("  " + key + ":");
    ASSERT_NE(at, std::string::npos) << key;
    cut.erase(at, cut.find('\n', at) - at + 1);
    std::ofstream(dir + "/synth/cut.yaml") << cut;
    std::string c = flown;
    c.replace(c.find("synth/gains.yaml"), 16, "synth/cut.yaml");
    std::ofstream(dir + "/cut.yaml") << c;
    const auto bad = run_qcd("simulate " + dir + "/cut.yaml --no-plots --out " + dir + "/b");
    EXPECT_EQ(bad.status, 2) << bad.output;
    EXPECT_NE(bad.output.find("cut.yaml:"), std::string::npos) << bad.output;
    EXPECT_NE(bad.output.find("missing required key '" + key + "' (a controller file carries the whole law that flies"),
              std::string::npos)
        << bad.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/b/trajectory.csv"));
  }
  // A channel's key removed: named with its channel.
  std::string no_eta = gains;
  no_eta.replace(no_eta.find(", eta: 1", no_eta.find("    z:")), 8, "");  // ", eta: 1" of z
  std::ofstream(dir + "/synth/no_eta.yaml") << no_eta;
  std::string c = flown;
  c.replace(c.find("synth/gains.yaml"), 16, "synth/no_eta.yaml");
  std::ofstream(dir + "/no_eta.yaml") << c;
  auto bad = run_qcd("simulate " + dir + "/no_eta.yaml --no-plots --out " + dir + "/b");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("key 'controller.gains.z': missing required key 'eta'"), std::string::npos) << bad.output;
  // Missing: the key, the path looked for, what was expected.
  c = flown;
  c.replace(c.find("synth/gains.yaml"), 16, "nowhere/gains.yaml");
  std::ofstream(dir + "/missing.yaml") << c;
  bad = run_qcd("simulate " + dir + "/missing.yaml --no-plots --out " + dir + "/m");
  EXPECT_EQ(bad.status, 2) << bad.output;
  for (const char* says : {"missing.yaml:", "key 'controller'", "nowhere/gains.yaml", "no such file", "a controller file"})
    EXPECT_NE(bad.output.find(says), std::string::npos) << says << "\n" << bad.output;
  // The old `gains: FILE` under a controller mapping: the file is the whole law, flown with `controller: PATH`.
  std::ofstream(dir + "/old.yaml") << text.substr(0, text.find("  gains:\n")) + "  gains: synth/gains.yaml\n" +
                                          text.substr(to);
  bad = run_qcd("simulate " + dir + "/old.yaml --no-plots --out " + dir + "/o");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("flown with `controller: PATH`"), std::string::npos) << bad.output;
  // A case whose dt_ctrl differs from the file's.
  std::ofstream(dir + "/dt.yaml") << "dt_ctrl: 0.001\n" + flown;
  bad = run_qcd("simulate " + dir + "/dt.yaml --no-plots --out " + dir + "/d");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("expected the control period of the controller file the case flies, 0.002 s"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/m/trajectory.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/o/trajectory.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/d/trajectory.csv"));
}

TEST(Cli, VersionFlagPrintsWhatTheVersionCommandPrints) {
  const auto flag = run_qcd("--version");
  const auto command = run_qcd("version");
  EXPECT_EQ(flag.status, 0) << flag.output;
  EXPECT_EQ(flag.output.rfind("qcd ", 0), 0u) << flag.output;
  EXPECT_EQ(flag.output, command.output);
}

TEST(Cli, AnUnknownCommandNamesItselfAndTheCommands) {
  const auto r = run_qcd("simulat x");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown command 'simulat'"), std::string::npos) << r.output;
  for (const char* c : {"simulate", "reproduce", "bound", "certify", "falsify", "synthesize", "identify", "fracop"})
    EXPECT_NE(r.output.find(c), std::string::npos) << c << ": " << r.output;
}

TEST(Cli, AnOutputThatCannotBeWrittenIsOneMessageAndExitTwo) {
  const std::string dir = fresh_dir("cli_unwritable");
  const std::string file = dir + "/a_file";
  std::ofstream(file) << "not a folder\n";
  for (const std::string& out : {file + "/out", std::string("/proc/qcd_out"), file}) {
    for (const std::string& command : {"simulate " + kCase, "falsify " + std::string(QCD_SOURCE_DIR) +
                                                                 "/tests/verify/cases/falsify_gentle.yaml"}) {
      const auto r = run_qcd(command + " --out " + out);
      EXPECT_EQ(r.status, 2) << command << " --out " << out << ": " << r.output;
      EXPECT_NE(r.output.find("cannot write the output: " + out), std::string::npos) << r.output;
      EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
      // Refused before any run: no progress line, no partial file beside it.
      EXPECT_EQ(r.output.find("falsify: screen"), std::string::npos) << r.output;
    }
  }
  EXPECT_EQ(qcd::testing::slurp(file), "not a folder\n");  // untouched
  EXPECT_FALSE(fs::exists("/proc/qcd_out"));
}

// Numbers in written YAML are the shortest text that reads back as the same
// double: 10⁵ random doubles (random bit patterns, every exponent) through
// exact_text and the YAML reader, bit for bit; and gains.yaml writes 0.33.
TEST(Cli, WrittenNumbersAreShortestAndReadBackBitIdentical) {
  std::mt19937_64 rng(20261217);
  int checked = 0;
  while (checked < 100000) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isfinite(v)) continue;
    ++checked;
    const std::string text = qcd::app::exact_text(v);
    const double back = qcd::app::YamlReader::parse("v: " + text, "test").number("v");
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(v)) << text;
  }
  EXPECT_EQ(qcd::app::exact_text(0.33), "0.33");
  EXPECT_EQ(qcd::app::exact_text(1.2), "1.2");
  std::array<qcd::ChannelGains<double>, qcd::kChannelCount> gains{};
  for (auto& g : gains) {
    g.kp = 5.5;
    g.kd = 0.33;
    g.lambda = 2;
    g.k = 20;
    g.a = 0.8;
    g.b = 0.65;
  }
  const std::string yaml = qcd::app::gains_mapping_yaml(gains, "  ");
  EXPECT_NE(yaml.find("kd: 0.33,"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("0.33000000000000002"), std::string::npos) << yaml;
}

}  // namespace

namespace {

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Cli, ReportIndexesFoldersWithTheVerdictOfTheirResultFiles) {
  // Two report folders whose result files are written here by hand, so the
  // expected one-liners follow from their fields alone.
  const fs::path dir = fresh_dir("cli_report");
  write_text(dir / "runs" / "cert" / "index.html", "<html></html>");
  write_text(dir / "runs" / "cert" / "certificate.json",
             R"({"verdict": "holds, envelope violated", "partial": false,
                 "volume_by_form": {"seed": {"holds": 0.25}, "energy": {"holds": 0.75}},
                 "tilt_feasibility": {"feasible": false}})");
  write_text(dir / "runs" / "fals" / "index.html", "<html></html>");
  write_text(dir / "runs" / "fals" / "falsification.json",
             R"({"requirements": {"settle_x": {"counterexample": true}, "tilt": {"counterexample": false}},
                 "simulations": 42, "partial": true})");
  const fs::path out = dir / "site";
  const auto r = run_qcd("report --out " + out.string() + " " + (dir / "runs" / "cert").string() + " " +
                         (dir / "runs" / "fals").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string html = read_text(out / "index.html");
  EXPECT_NE(html.find("href=\"../runs/cert/index.html\""), std::string::npos) << html;
  EXPECT_NE(html.find("href=\"../runs/fals/index.html\""), std::string::npos) << html;
  EXPECT_NE(html.find("verdict holds, envelope violated; energy form holds on 75 % of P, seed form on 25 %; "
                      "tilt limit: no gains can hold"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("counterexamples to 1 of 2 requirements (settle_x) in 42 simulations (PARTIAL"),
            std::string::npos)
      << html;
  // Nothing but the index was written.
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(Cli, ReportRefusesAFolderThatIsNoReport) {
  const fs::path dir = fresh_dir("cli_report_bad");
  fs::create_directories(dir / "empty");
  const auto r = run_qcd("report --out " + (dir / "site").string() + " " + (dir / "empty").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("empty: not a qcd report folder (no index.html)"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "site"));
  write_text(dir / "other" / "index.html", "<html></html>");
  const auto s = run_qcd("report --out " + (dir / "site").string() + " " + (dir / "other").string());
  EXPECT_EQ(s.status, 2) << s.output;
  EXPECT_NE(s.output.find("other: no qcd result file"), std::string::npos) << s.output;
  EXPECT_FALSE(fs::exists(dir / "site"));
}

TEST(Cli, NoCommandWritesBesideItsOutputFolder) {
  // qcd falsify (a short search) into DIR/out leaves DIR with out alone,
  // even when DIR already holds an index.html of the user's.
  const fs::path dir = fresh_dir("cli_no_outside");
  write_text(dir / "index.html", "mine");
  const std::string c = std::string(QCD_SOURCE_DIR) + "/tests/verify/cases/falsify_gentle.yaml";
  const auto r = run_qcd("falsify " + c + " --no-plots --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path().filename().string());
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{"index.html", "out"}));
  EXPECT_EQ(read_text(dir / "index.html"), "mine");
}

}  // namespace

namespace {

TEST(Cli, NoPlotsRemovesTheFiguresOfAnEarlierRun) {
  const fs::path dir = fresh_dir("cli_no_plots");
  const std::string out = (dir / "out").string();
  ASSERT_EQ(run_qcd("simulate " + kCase + " --out " + out).status, 0);
  std::size_t before = 0;
  for (const auto& e : fs::directory_iterator(dir / "out" / "plots")) before += e.path().extension() == ".svg";
  ASSERT_GT(before, 0u);  // gnuplot drew them
  const auto r = run_qcd("simulate " + kCase + " --no-plots --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  std::size_t after = 0;
  for (const auto& e : fs::directory_iterator(dir / "out" / "plots")) after += e.path().extension() == ".svg";
  EXPECT_EQ(after, 0u);
  EXPECT_TRUE(fs::exists(dir / "out" / "trajectory.csv"));
}

}  // namespace

namespace {

TEST(Reports, ComparisonPlotsDrawEachControllersOwnAttitudeCommand) {
  // Two runs whose φ commands differ: the φ figure must carry both commands
  // (each in its run's colour), not the first run's as "reference"; z keeps
  // the one shared trajectory.
  if (!qcd::reports::gnuplot_available()) GTEST_SKIP() << "gnuplot not installed";
  std::vector<qcd::reports::RunSignals> runs(2);
  for (int r = 0; r < 2; ++r) {
    runs[std::size_t(r)].label = r == 0 ? "ALPHA" : "BRAVO";
    for (int k = 0; k <= 100; ++k) {
      const double t = 0.01 * k;
      runs[std::size_t(r)].t.push_back(t);
      for (int c = 0; c < 6; ++c) {
        runs[std::size_t(r)].output[std::size_t(c)].push_back(0.5 * t);
        runs[std::size_t(r)].reference[std::size_t(c)].push_back(c < 3 ? (r + 1) * 0.1 : 1.0);
      }
    }
  }
  const fs::path dir = fresh_dir("reports_comparison");
  std::vector<std::string> notes;
  const auto files = qcd::reports::plot_comparison(runs, dir.string(), "cmp", "test", &notes);
  ASSERT_FALSE(files.empty());
  const std::string phi = read_text(dir / "cmp_phi.svg"), z = read_text(dir / "cmp_z.svg");
  EXPECT_NE(phi.find("ALPHA command"), std::string::npos);
  EXPECT_NE(phi.find("BRAVO command"), std::string::npos);
  EXPECT_EQ(phi.find("reference"), std::string::npos);
  EXPECT_NE(z.find("reference"), std::string::npos);
  EXPECT_EQ(z.find("command"), std::string::npos);
}

}  // namespace

namespace {

TEST(Cli, EveryNthStepKeepsThoseRowsOfTheFullTrajectoryAndTheSameMetrics) {
  const fs::path dir = fresh_dir("cli_every");
  ASSERT_EQ(run_qcd("simulate " + kCase + " --no-plots --out " + (dir / "full").string()).status, 0);
  const auto r = run_qcd("simulate " + kCase + " --no-plots --every 7 --out " + (dir / "sparse").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> full, sparse;
  {
    std::ifstream a(dir / "full" / "trajectory.csv"), b(dir / "sparse" / "trajectory.csv");
    for (std::string line; std::getline(a, line);) full.push_back(line);
    for (std::string line; std::getline(b, line);) sparse.push_back(line);
  }
  ASSERT_GT(full.size(), 100u);
  // Header, then data rows 0, 7, 14, … and the last one, byte for byte.
  const std::size_t data = full.size() - 1;
  const std::size_t expected = (data - 1) / 7 + 1 + ((data - 1) % 7 != 0 ? 1 : 0);
  ASSERT_EQ(sparse.size(), 1 + expected);
  EXPECT_EQ(sparse[0], full[0]);
  for (std::size_t k = 0; k + 1 < expected; ++k) EXPECT_EQ(sparse[1 + k], full[1 + 7 * k]) << k;
  EXPECT_EQ(sparse.back(), full.back());
  // The metrics are those of the whole run.
  const std::string fj = read_text(dir / "full" / "summary.json"), sj = read_text(dir / "sparse" / "summary.json");
  EXPECT_NE(sj.find("\"trajectory_every\": 7"), std::string::npos) << sj;
  const auto metrics = [](const std::string& j) { return j.substr(j.find("\"metrics\""), j.find("\"plant\"") - j.find("\"metrics\"")); };
  EXPECT_EQ(metrics(fj), metrics(sj));
  const auto bad = run_qcd("simulate " + kCase + " --every 0 --out " + (dir / "bad").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--every"), std::string::npos) << bad.output;
}

}  // namespace
