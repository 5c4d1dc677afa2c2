// Hardening (issue 9), through the real binary and the real loaders:
//  - every input libFuzzer found or was seeded with (tests/fuzz/regressions,
//    tests/fuzz/seeds) either loads or is rejected with InputError;
//  - Ctrl-C (SIGINT, sent with kill(2) to a fork/exec'd `qcd`) during
//    synthesize and identify: exit status 0, whole output files under their
//    final names, the result marked partial;
//  - singular configurations end as named results without NaN in any output
//    file: |θ| reaching π/2 in `qcd simulate` (at the closed-form time), and a
//    rank-deficient identification;
//  - determinism: simulate, bound, synthesize and identify run twice give
//    byte-identical data files; synthesize and identify on 1 and 2 threads
//    agree to 1e-12.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/controller_file.hpp"
#include "app/yaml_reader.hpp"
#include "core/params.hpp"
#include "tests/design/test_identify_synthetic.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;
using qcd::testing::CommandRun;
using qcd::testing::run_qcd;

const std::string kSource = QCD_SOURCE_DIR;

fs::path scratch(const std::string& name) {
  const auto dir = fs::path(QCD_BINARY_DIR) / "test_scratch" / ("hardening_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// "nan" or "inf" as a token (not inside a word such as "info" or "infeasible").
bool has_nonfinite_token(const std::string& text) {
  std::string low(text);
  std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  for (const std::string w : {"nan", "inf"}) {
    for (std::size_t at = low.find(w); at != std::string::npos; at = low.find(w, at + 1)) {
      const bool left = at == 0 || !std::isalpha(static_cast<unsigned char>(low[at - 1]));
      const std::size_t end = at + 3;
      const bool right = end >= low.size() || !std::isalpha(static_cast<unsigned char>(low[end])) ||
                         low.compare(end, 5, "inity") == 0;
      if (left && right) return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------- fuzz regressions

/// Loads `path` with the real loader of `target`; InputError is an accepted outcome.
void load_with(const std::string& target, const fs::path& path) {
  try {
    if (target == "fuzz_gains") {
      (void)read_controller_file(path.string());
    } else if (target == "fuzz_case_file") {
      (void)load_case(path.string());
    } else {
      const CsvTable t = read_csv(path.string(), {"t"});
      (void)t.column("t");
    }
  } catch (const InputError&) {
  }
}

TEST(Hardening, FuzzRegressionInputsLoadOrGiveInputError) {
  int n = 0;
  for (const std::string target : {"fuzz_case_file", "fuzz_csv", "fuzz_gains"})
    for (const auto& dir : {fs::path(kSource) / "tests/fuzz/regressions" / target, fs::path(kSource) / "tests/fuzz/seeds" / target})
      for (const fs::path& f : files_in(dir)) {
        SCOPED_TRACE(f.string());
        EXPECT_NO_FATAL_FAILURE(load_with(target, f));
        ++n;
      }
  EXPECT_GE(n, 2) << "the seed inputs are missing";
}

TEST(Hardening, GainSeedsLoadWithTheirWrittenValues) {
  const auto f = read_controller_file(kSource + "/tests/fuzz/seeds/fuzz_gains/block_style.yaml");
  const auto& g = f.config.gains;
  // theta is an alias of phi's anchored block; x and y carry the range ends a = 1, b close to 1.
  EXPECT_EQ(g[kChTheta].kp, 9.0);
  EXPECT_EQ(g[kChTheta].ki, 1.24);
  EXPECT_EQ(g[kChPhi].b, 0.65);
  EXPECT_EQ(g[kChX].a, 1.0);
  EXPECT_EQ(g[kChY].a, 1e-3);
  EXPECT_EQ(g[kChY].b, 0.999);
  EXPECT_EQ(f.config.nominal.m, 1.12);  // the paper vehicle, by value
  // Round trip through the writer (shortest round-trip text) is exact, field for field.
  std::string why;
  EXPECT_TRUE(same_controller(f, parse_controller_file(controller_file_yaml(f, "round trip"), "round-trip"), &why)) << why;
}

// ---------------------------------------------------------------- SIGINT

/// A `qcd` child process with its stderr on a pipe (stdout to a file).
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& stdout_file) {
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 2);
      close(fds[0]);
      close(fds[1]);
      if (std::FILE* f = std::fopen(stdout_file.c_str(), "w")) dup2(fileno(f), 1);
      std::vector<char*> argv;
      std::string exe = QCD_EXE;
      argv.push_back(exe.data());
      std::vector<std::string> copy = args;
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    err_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (err_ >= 0) close(err_);
  }
  bool started() const { return pid_ > 0 && err_ >= 0; }

  /// Reads stderr until `needle` appears (true) or EOF / timeout (false).
  bool wait_for(const std::string& needle, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (stderr_.find(needle) == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0 || !read_some(int(std::min<long long>(left, 1000)))) {
        if (std::chrono::steady_clock::now() >= end || eof_) return stderr_.find(needle) != std::string::npos;
      }
    }
    return true;
  }
  void interrupt() { kill(pid_, SIGINT); }
  /// Drains stderr and waits for the exit; −1 (after SIGKILL) on timeout or a signal death.
  int wait_exit(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!eof_ && std::chrono::steady_clock::now() < end) read_some(200);
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      usleep(20000);
    }
    return -1;
  }
  const std::string& err() const { return stderr_; }

 private:
  bool read_some(int timeout_ms) {
    if (eof_) return false;
    pollfd p{err_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[4096];
    const ssize_t n = read(err_, buf, sizeof buf);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    stderr_.append(buf, std::size_t(n));
    return true;
  }
  pid_t pid_ = -1;
  int err_ = -1;
  bool eof_ = false, reaped_ = false;
  std::string stderr_;
};

// A short closed-loop synthesis: one 2 s scenario, the 24 gains kp, kd, λ, k
// free, tolerances that cannot stop it within a few iterations.
std::string synthesis_case(int threads, int max_iterations) {
  return "name: hardening_synthesis\nvehicle: paper\nduration: 2.0\ndt_ctrl: 0.002\ncontroller:\n  type: pfoid_smc_bs\n"
         "  switching: tanh\n  boundary_layer: 1.0\n  gains:\n"
         "    all: {kp: 6, ki: 1.0, kd: 0.5, lambda: 3, k: 10, gamma: 1, eta: 1, a: 0.8, b: 0.65}\n"
         "    phi: {kp: 9, ki: 1.24, kd: 0.33, lambda: 1, k: 19, a: 0.8, b: 0.65}\n"
         "    theta: {kp: 9, ki: 1.36, kd: 0.33, lambda: 1, k: 19, a: 0.8, b: 0.65}\n"
         "trajectory: {type: step, from: [0, 0, 0], to: [0.5, -0.3, 0.5], psi: 0.3}\n"
         "disturbances: {aero_amplitude: 1.0, sensor_amplitude: 1.0, external_scale: 0.1, seed: 5}\n"
         "scenarios:\n  - name: t1\n"
         "synthesis:\n  free: [kp, kd, lambda, k]\n  orders: {free: false}\n  samples: 100\n  gradient_check: false\n"
         "  function_tolerance: 1.0e-300\n  max_iterations: " +
         std::to_string(max_iterations) + "\n  threads: " + std::to_string(threads) + "\n";
}

/// Runs `qcd args...` with its output in `out`, sends SIGINT as soon as its
/// stderr shows `line`, and checks that the run ends as a result: exit status
/// 0 and whole files under their final names (no temporary left behind).
/// Returns `out/json_file` parsed (it throws if the file is truncated) and,
/// in `err`, what the process wrote on stderr.
nlohmann::json interrupted_run(const std::vector<std::string>& args, const fs::path& dir, const fs::path& out,
                               const std::string& line, const std::string& json_file, std::string* err = nullptr) {
  Child child(args, dir / "stdout.txt");
  EXPECT_TRUE(child.started());
  if (!child.started() || !child.wait_for(line, 600.0)) {
    ADD_FAILURE() << "no \"" << line << "\" on stderr: " << child.err();
    return nlohmann::json::object();
  }
  child.interrupt();
  EXPECT_EQ(child.wait_exit(600.0), 0) << child.err();  // an interrupted run is a result, exit status kExitOk
  if (err) *err = child.err();
  for (const fs::path& f : files_in(out)) EXPECT_NE(f.extension().string(), ".partial") << f;
  return nlohmann::json::parse(slurp(out / json_file));
}

TEST(Hardening, SigintDuringSynthesisKeepsTheBestIterateMarkedPartial) {
  const fs::path dir = scratch("sigint_synthesis");
  write(dir / "case.yaml", synthesis_case(1, 1000));
  const fs::path out = dir / "out";
  // Ceres reports iteration 0 after the first evaluation; interrupt then.
  const nlohmann::json j = interrupted_run({"synthesize", (dir / "case.yaml").string(), "--out", out.string()}, dir, out,
                                           "synthesize: iter", "synthesis.json");
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_LT(j["iterations"].size(), 1000u);
  EXPECT_NO_THROW((void)read_controller_file((out / "gains.yaml").string()));
  EXPECT_NE(slurp(out / "gains.yaml").find("PARTIAL (interrupted)"), std::string::npos);
  EXPECT_NE(slurp(out / "report.md").find("PARTIAL"), std::string::npos);
  // The kept gains are the best iterate: their cost is no higher than the start.
  EXPECT_LE(j["final_cost"].get<double>(), j["initial_cost"].get<double>());
  EXPECT_FALSE(has_nonfinite_token(slurp(out / "gains.yaml")));
}

TEST(Hardening, SigintDuringIdentificationKeepsTheBestIterateMarkedPartial) {
  const fs::path dir = scratch("sigint_identify");
  const fs::path out = dir / "out";
  std::string err;
  const nlohmann::json j = interrupted_run({"identify", kSource + "/cases/identify/crazyflie_log10_test.yaml", "--data",
                                            kSource + "/data/crazyflie/log10_30_66.csv", "--out", out.string()},
                                           dir, out, "identify: iteration", "identification.json", &err);
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_EQ(j["status"], "interrupted");
  // vehicle.yaml loads, or (an early iterate can break the inertias'
  // triangle inequality; which one depends on when the signal lands) it is
  // absent and identification.json says why. fit.csv through the real CSV reader.
  if (j["vehicle_file"].is_null()) {
    EXPECT_FALSE(fs::exists(out / "vehicle.yaml"));
    EXPECT_TRUE(j["vehicle_problem"].is_string()) << j.dump(2);
  } else {
    EXPECT_NO_THROW((void)read_vehicle(YamlReader::open((out / "vehicle.yaml").string()), "vehicle"));
    EXPECT_EQ(slurp(out / "vehicle.yaml").rfind("# PARTIAL (interrupted)", 0), 0u);  // marked, first line
  }
  EXPECT_NO_THROW((void)read_csv((out / "fit.csv").string()));
  EXPECT_NE(slurp(out / "report.md").find("interrupted"), std::string::npos);
}

/// `text` with the first `from` replaced by `to` (which must occur).
std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Ctrl-C inside the first, long design run (a 60 s scenario, the gradient
// check on): every closed-loop run polls the flag, so the process answers
// within 2 s with a "stopping" line and a partial result (issue 19).
TEST(Hardening, SigintInTheFirstSecondOfSynthesisEndsWithinTwoSeconds) {
  const fs::path dir = scratch("sigint_synthesis_early");
  std::string text = synthesis_case(2, 1000);
  text = with(text, "duration: 2.0", "duration: 60.0");
  text = with(text, "gradient_check: false", "gradient_check: true");
  write(dir / "case.yaml", text);
  const fs::path out = dir / "out";
  Child child({"synthesize", (dir / "case.yaml").string(), "--out", out.string()}, dir / "stdout.txt");
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(child.wait_for("Ctrl-C stops", 60.0)) << child.err();  // the first line, before any run
  usleep(300000);  // inside the first Jet run (it alone takes several seconds)
  const auto t0 = std::chrono::steady_clock::now();
  child.interrupt();
  const int status = child.wait_exit(2.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(status, 0) << "exit within 2 s: " << seconds << " s\n" << child.err();
  EXPECT_LT(seconds, 2.0);
  EXPECT_NE(child.err().find("stopping"), std::string::npos) << child.err();
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "synthesis.json"));
  EXPECT_TRUE(j["partial"].get<bool>()) << j.dump(1);
  EXPECT_NO_THROW((void)read_controller_file((out / "gains.yaml").string()));
  EXPECT_NE(slurp(out / "gains.yaml").find("PARTIAL (interrupted)"), std::string::npos);
}

/// Sends SIGINT once `line` is on stderr; the exit must follow within 1 s
/// with a "stopping" line (issue 19: every phase answers Ctrl-C).
double seconds_to_exit_after_sigint(const std::vector<std::string>& args, const fs::path& dir, const std::string& line,
                                    std::string* err) {
  Child child(args, dir / "stdout.txt");
  EXPECT_TRUE(child.started());
  if (!child.started() || !child.wait_for(line, 120.0)) {
    ADD_FAILURE() << "no \"" << line << "\" on stderr: " << child.err();
    return 1e9;
  }
  const auto t0 = std::chrono::steady_clock::now();
  child.interrupt();
  const int status = child.wait_exit(10.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(status, 0) << child.err();
  EXPECT_NE(child.err().find("stopping"), std::string::npos) << child.err();
  *err = child.err();
  return seconds;
}

// In the runs (each polls the flag every 64 steps) and in the figures that
// follow them (render_svg skips once the flag is up; gnuplot is waited for
// without std::system's SIGINT masking, which lost a Ctrl-C sent to qcd).
TEST(Hardening, SigintDuringReproductionRunsOrItsFiguresEndsWithinOneSecond) {
  for (const std::string line : {"qcd reproduce: [1/", "motor lag [42/42]"}) {
    SCOPED_TRACE(line);
    const fs::path dir = scratch("sigint_reproduce");
    const fs::path out = dir / "out";
    std::string err;
    const double seconds = seconds_to_exit_after_sigint({"reproduce", "--out", out.string()}, dir, line, &err);
    EXPECT_LT(seconds, 1.0) << err;
    ASSERT_TRUE(fs::exists(out / "reproduction.json"));
    const std::string report = slurp(out / "report.md");
    if (line[0] == 'q') EXPECT_NE(report.find("not run (interrupted)"), std::string::npos);
    else EXPECT_NE(report.find("plot skipped: interrupted by the user"), std::string::npos);
    for (const fs::path& f : files_in(out)) EXPECT_NE(f.extension().string(), ".partial") << f;
  }
}

// A streamed hour of flight stopped after its first second: the trajectory so
// far under its final name with a closing "# PARTIAL" line, no metrics.
TEST(Hardening, SigintDuringALongSimulationEndsWithinOneSecondMarkedPartial) {
  const fs::path dir = scratch("sigint_simulate");
  write(dir / "case.yaml", with(slurp(kSource + "/cases/paper/t1_smc_bs_nominal_sen0p1.yaml"), "duration: 15.0",
                                "duration: 3600.0"));
  const fs::path out = dir / "out";
  std::string err;
  const double seconds = seconds_to_exit_after_sigint(
      {"simulate", (dir / "case.yaml").string(), "--out", out.string(), "--every", "100"}, dir, "Ctrl-C stops", &err);
  EXPECT_LT(seconds, 1.0) << err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_TRUE(j["metrics"]["x"]["rmse"].is_null());
  EXPECT_LT(j["steps"].get<long>(), 3'600'000);
  const std::string csv = slurp(out / "trajectory.csv");
  EXPECT_NE(csv.rfind("\n# PARTIAL: interrupted by the user"), std::string::npos);
  EXPECT_NO_THROW((void)read_csv((out / "trajectory.csv").string()));
  EXPECT_FALSE(fs::exists(out / "trajectory.csv.partial"));
}

TEST(Hardening, SigintDuringFalsificationKeepsTheWorstSoFarMarkedPartial) {
  const fs::path dir = scratch("sigint_falsify");
  // The demo without motor lag (every run finishes, so the descents run) and
  // a budget of hours: the signal lands in the first descent.
  std::string text = with(slurp(kSource + "/cases/falsify/paper_pfoid.yaml"), "T_m: [0, 0.03]", "T_m: [0, 0]");
  text = with(text, "budget: {simulations: 200, seconds: 300}", "budget: {simulations: 100000, seconds: 30000}");
  write(dir / "case.yaml", with(text, "starts: 1", "starts: 50"));
  const fs::path out = dir / "out";
  const nlohmann::json j = interrupted_run({"falsify", (dir / "case.yaml").string(), "--out", out.string()}, dir, out,
                                           "falsify: descent", "falsification.json");
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_EQ(j["termination"], "interrupted");
  EXPECT_LT(j["simulations"].get<long>(), 1000);
  // The screen's worst is kept: settle_x fails at the centre already.
  EXPECT_TRUE(j["requirements"]["settle_x"]["counterexample"].get<bool>());
  EXPECT_NE(slurp(out / "report.md").find("PARTIAL"), std::string::npos);
  EXPECT_FALSE(has_nonfinite_token(slurp(out / "falsification.json")));
}

TEST(Hardening, SigintDuringDesignKeepsTheBestCertifiedGainsMarkedPartial) {
  const fs::path dir = scratch("sigint_design");
  // The small design case with a requirement no gains meet (settle within
  // 0.1 % by 1 s) and 50 rounds: round 1's gains are certified (k_z raised
  // above d⁺_z), and the loop goes on; the signal lands in round 2.
  std::string text = with(slurp(kSource + "/tests/loop/cases/design_small.yaml"), "settle(z, 10 %, 3 s)",
                          "settle(z, 0.1 %, 1 s)");
  write(dir / "case.yaml", with(text, "max_rounds: 3", "max_rounds: 50"));
  const fs::path out = dir / "out";
  const nlohmann::json j = interrupted_run({"design", (dir / "case.yaml").string(), "--out", out.string()}, dir, out,
                                           "design: round 2: synthesis", "design.json");
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_EQ(j["status"], "not achieved");
  EXPECT_TRUE(j["gains_certified"].get<bool>());
  EXPECT_EQ(j["gains_round"], 1);
  EXPECT_LT(j["rounds"].size(), 50u);
  EXPECT_EQ(j["gains"], "gains.yaml");
  EXPECT_NO_THROW((void)read_controller_file((out / "gains.yaml").string()));
  EXPECT_NE(slurp(out / "gains.yaml").find("PARTIAL (interrupted)"), std::string::npos);
  EXPECT_NE(slurp(out / "gains.yaml").find("certified over P"), std::string::npos);
  EXPECT_NE(slurp(out / "report.md").find("PARTIAL"), std::string::npos);
}

TEST(Hardening, SigintDuringBoundKeepsTheBracketsSoFarMarkedPartial) {
  const fs::path dir = scratch("sigint_bound");
  // 2000 Ipopt starts per channel and sign: minutes of work, so the signal
  // lands in the first channel.
  write(dir / "case.yaml", with(slurp(kSource + "/cases/bound/paper_box.yaml"), "starts: 8,", "starts: 2000,"));
  const fs::path out = dir / "out";
  const nlohmann::json j = interrupted_run({"bound", (dir / "case.yaml").string(), "--out", out.string()}, dir, out,
                                           "bound: 6 channels", "bounds.json");
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_TRUE(j["partial"].get<bool>());
  // What it has is a bracket (lower from a witness, upper from the interval
  // search so far) around the value the uninterrupted run finds (55.8057451
  // over physical vehicles, bench/RESULTS.md); channels not reached are absent, not zero.
  ASSERT_TRUE(j["channels"].contains("phi")) << j.dump(2);
  EXPECT_FALSE(j["channels"].contains("y")) << j.dump(2);
  EXPECT_LE(j["channels"]["phi"]["lower"].get<double>(), 55.8057451 + 1e-6);
  EXPECT_GE(j["channels"]["phi"]["upper"].get<double>(), 55.8057451 - 1e-6);
  EXPECT_NE(slurp(out / "bounds.md").find("Partial"), std::string::npos);
  EXPECT_FALSE(has_nonfinite_token(slurp(out / "bounds.json")));
}

TEST(Hardening, SigintDuringCertifyKeepsThePavingSoFarMarkedPartial) {
  const fs::path dir = scratch("sigint_certify");
  // A width limit of 1e-9 and no box budget: the paving would run for hours.
  std::string text = slurp(kSource + "/cases/certify/paper_mass20.yaml");
  text = with(text, "width_limit: 0.03125", "width_limit: 1.0e-9");
  text = with(text, "  max_boxes: 20000\n  time_limit: 600", "  max_boxes: 100000000\n  time_limit: 600");
  write(dir / "case.yaml", text);
  const fs::path out = dir / "out";
  const nlohmann::json j = interrupted_run({"certify", (dir / "case.yaml").string(), "--out", out.string()}, dir, out,
                                           "certify: paving", "certificate.json");
  ASSERT_TRUE(j.contains("partial")) << j.dump(2);
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_EQ(j["stats"]["stopped_by"].get<std::string>().rfind("interrupted", 0), 0u) << j["stats"].dump(2);
  // The boxes decided so far keep their labels; the rest is undecided, and
  // the three volume fractions of each form still add up to the whole box.
  for (const char* form : {"seed", "energy"}) {
    const auto& v = j["volume_by_form"][form];
    EXPECT_NEAR(v["holds"].get<double>() + v["violated"].get<double>() + v["undecided"].get<double>(), 1.0, 1e-9) << form;
  }
  EXPECT_NE(slurp(out / "report.md").find("PARTIAL"), std::string::npos);
}

// ---------------------------------------------------------------- named results, no NaN

TEST(Hardening, PitchTorqueReachesHalfPiAsANamedDivergenceAtTheClosedFormTime) {
  // Open loop, ideal rotors without lag and without rotor inertia (Jr = 0:
  // with Jr the unequal rotor speeds give Ω̄ ≠ 0 and a gyroscopic φ̇), constant
  // u_theta: θ̈ = (l/Jyy)·u_theta exactly (φ̇ = ψ̇ = 0, so the drift is 0) and RK4 integrates the quadratic
  // θ = ½ β u t² exactly: θ reaches π/2 at t* = sqrt(π/(β u)); the run stops
  // after the control step that crosses it, at ceil(t*/dt)·dt.
  const QuadParams p = paper_params();
  const double beta = p.l / p.Jyy, dt = 0.001;
  const double u = std::numbers::pi / (beta * 0.3004 * 0.3004);  // t* = 0.3004 s, away from the grid
  char text[512];
  std::snprintf(text, sizeof text,
                "name: pitch_over\nvehicle: {preset: paper, Jr: 0, actuator: {speed_lag: 0}}\nduration: 1.0\ndt_ctrl: %.17g\n"
                "controller: open_loop\ninputs:\n  constant: {u_z: %.17g, u_theta: %.17g}\n",
                dt, p.m * p.g, u);
  const fs::path dir = scratch("pitch_over");
  write(dir / "case.yaml", text);
  const CommandRun r = run_qcd("simulate " + (dir / "case.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "out/summary.json"));
  EXPECT_EQ(j["status"], "diverged");
  EXPECT_EQ(j["diverged_reason"], "|theta| reached pi/2");
  const double t_star = std::sqrt(std::numbers::pi / (beta * u));
  EXPECT_NEAR(j["diverged_at"].get<double>(), std::ceil(t_star / dt) * dt, 1e-12);
  const std::string csv = slurp(dir / "out/trajectory.csv");
  EXPECT_FALSE(has_nonfinite_token(csv));
  const CsvTable t = read_csv((dir / "out/trajectory.csv").string(), {"t", "theta"});
  EXPECT_GT(t.rows.size(), 250u);
}

/// A synthetic yaw-only flight log (CSV, Crazyflie columns) and a case around
/// it with `free` parameters, in `dir`.
void write_synthetic_identification(const fs::path& dir, const std::string& free, int threads, int max_iterations = 15) {
  QuadParams truth = test::synthetic_truth();
  truth.Jr = 0.0;
  test::SyntheticOptions so;
  so.duration = 1.2;
  so.roll_pitch_rate = 0.0;
  so.substeps = 4;
  so.sigma_gyro = 0.01;
  so.sigma_acc = 0.1;
  so.gaps = {0.6};
  so.cutoffs = {};
  const design::FlightLog log = test::synthetic_log(truth, so);
  write(dir / "log.csv", test::synthetic_csv(log));
  std::ostringstream y;
  y.precision(17);
  y << "name: synthetic\nvehicle:\n  preset: crazyflie2\n  Jxx: " << truth.Jxx << "\n  Jyy: " << truth.Jyy
    << "\n  Jzz: " << truth.Jzz << "\n  Jr: 0\n  actuator: {kind: command, motor_lag: " << truth.actuator.motor_lag
    << ", c0: " << truth.actuator.c0 << ", c1: " << truth.actuator.c1 << ", c2: " << truth.actuator.c2 << "}\n  rotors:\n";
  for (const auto& r : truth.layout.rotors)
    y << "    - {position: [" << r.position(0) << ", " << r.position(1) << ", 0], spin: " << r.spin << "}\n";
  y << "  yaw_per_thrust: " << truth.layout.yaw_per_thrust << "\n";
  y << "identification:\n  windows: [[10.0, 11.2]]\n  max_iterations: " << max_iterations << "\n  threads: " << threads
    << "\n  free:\n" << free;
  write(dir / "case.yaml", y.str());
}

const std::string kRankDeficientFree =
    "    K_tau: {lower: 0.0001, upper: 0.1}\n    Jzz: {lower: 1.0e-6, upper: 1.0e-3}\n"
    "    Jxx: {lower: 1.0e-7, upper: 1.0e-3}\n";

TEST(Hardening, RankDeficientIdentificationWritesNoNan) {
  // Yaw-only data and K_tau, Jzz free: only K_tau/Jzz is in the data (rank
  // deficiency by one); Jxx gets no excitation (a zero column).
  const fs::path dir = scratch("rank_deficient");
  write_synthetic_identification(dir, kRankDeficientFree, 1);
  const CommandRun r = run_qcd("identify " + (dir / "case.yaml").string() + " --data " + (dir / "log.csv").string() +
                               " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto files = files_in(dir / "out");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) {
    if (f.extension() == ".svg") continue;  // plots: gnuplot's own text
    EXPECT_FALSE(has_nonfinite_token(slurp(f))) << f << " holds a NaN or infinity";
  }
  // The fit puts Jxx at 4.8e-7 and Jzz at 7.6e-5 (fitting the x/y gyro noise,
  // see below): no vehicle.yaml the other commands would reject, and the reason.
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "out/identification.json"));
  EXPECT_TRUE(j["vehicle_file"].is_null());
  EXPECT_EQ(j["vehicle_problem"], "inertias violate Jxx + Jyy >= Jzz");
  EXPECT_FALSE(fs::exists(dir / "out/vehicle.yaml"));
  EXPECT_NE(r.output.find("vehicle.yaml not written"), std::string::npos) << r.output;
}

// Yaw-only data with K_tau and Jzz free: the fit shows the pair cannot be
// separated, holds Jzz at the case's value, solves again and reports the
// combination. (With Jxx free as well, as in the test above, the noisy x/y
// gyro and the free segment rates separate them weakly: measured 14 Dec 2026,
// one standard error along the K_tau/Jzz direction moves them by 92 %, below
// the 100 % limit, and Jxx fits the noise with a cost 1.2 lower than at its
// true value; they are then reported with standard errors of 45-94 %.)
TEST(Hardening, RankDeficientIdentificationNamesTheCombination) {
  const fs::path dir = scratch("rank_deficient_named");
  write_synthetic_identification(dir, "    K_tau: {lower: 0.0001, upper: 0.1}\n    Jzz: {lower: 1.0e-6, upper: 1.0e-3}\n", 1,
                                 100);
  const CommandRun r = run_qcd("identify " + (dir / "case.yaml").string() + " --data " + (dir / "log.csv").string() +
                               " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "out/identification.json"));
  // The named result: not identifiable, no standard error, the pair reported as a combination.
  for (const char* name : {"K_tau", "Jzz"}) {
    EXPECT_FALSE(j["parameters"][name]["identifiable"].get<bool>()) << name;
    EXPECT_TRUE(j["parameters"][name]["std"].is_null()) << name;
  }
  ASSERT_EQ(j["unidentifiable"].size(), 1u) << j.dump(2);
  const nlohmann::json& u = j["unidentifiable"][0];
  EXPECT_EQ(u["combination"], "K_tau/Jzz") << u.dump(2);
  const QuadParams truth = test::synthetic_truth();
  const double ratio = truth.layout.yaw_per_thrust / truth.Jzz, value = u["value"], sd = u["std"];
  std::printf("K_tau/Jzz = %.6g +- %.3g, truth %.6g\n", value, sd, ratio);
  EXPECT_GT(sd, 0.0);
  EXPECT_LT(std::abs(value - ratio), 3.0 * sd);
  // Jzz stays at the case's value; the vehicle file loads.
  const QuadParams fitted = read_vehicle(YamlReader::open((dir / "out/vehicle.yaml").string()), "vehicle");
  EXPECT_EQ(fitted.Jzz, truth.Jzz);
  EXPECT_NEAR(fitted.layout.yaw_per_thrust / fitted.Jzz, value, 1e-9 * value);
}

// ---------------------------------------------------------------- determinism

/// `j` without its wall-clock fields (every key named "seconds", at any depth).
nlohmann::json without_seconds(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [k, v] : j.items()) v = without_seconds(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = without_seconds(v);
  }
  return j;
}

/// Runs `args` (with OUT replaced by the output directory) twice: `data_files`
/// must be byte-identical, `json_files` identical once the wall-clock
/// "seconds" fields are removed (and otherwise byte-identical in layout).
void expect_byte_identical(const std::string& name, const std::string& args, const std::vector<std::string>& data_files,
                           const std::vector<std::string>& json_files = {}) {
  const fs::path dir = scratch("determinism_" + name);
  std::string a = args, b = args;
  a.replace(a.find("OUT"), 3, (dir / "a").string());
  b.replace(b.find("OUT"), 3, (dir / "b").string());
  const CommandRun ra = run_qcd(a), rb = run_qcd(b);
  ASSERT_EQ(ra.status, 0) << ra.output;
  ASSERT_EQ(rb.status, 0) << rb.output;
  for (const std::string& f : data_files) {
    SCOPED_TRACE(name + ": " + f);
    ASSERT_TRUE(fs::exists(dir / "a" / f));
    const std::string x = slurp(dir / "a" / f), y = slurp(dir / "b" / f);
    EXPECT_FALSE(x.empty());
    EXPECT_TRUE(x == y) << "differs between two runs";
  }
  for (const std::string& f : json_files) {
    SCOPED_TRACE(name + ": " + f);
    ASSERT_TRUE(fs::exists(dir / "a" / f));
    const nlohmann::json x = nlohmann::json::parse(slurp(dir / "a" / f)), y = nlohmann::json::parse(slurp(dir / "b" / f));
    EXPECT_TRUE(without_seconds(x).dump(2) == without_seconds(y).dump(2)) << "differs between two runs beyond \"seconds\"";
  }
}

TEST(Hardening, SimulateTwiceIsByteIdentical) {
  expect_byte_identical("simulate",
                        "simulate " + kSource + "/cases/paper/t1_pfoid_smc_bs_wind_sen1.yaml --no-plots --out OUT",
                        {"trajectory.csv", "summary.json"});
}

TEST(Hardening, BoundTwiceIsByteIdenticalApartFromSeconds) {
  // The paper box with small limits: max_boxes ends the search, never the time limit.
  std::string text = slurp(kSource + "/cases/bound/paper_box.yaml");
  auto sub = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  sub("channels: [phi, theta, psi, z, x, y]", "channels: [phi, z]");
  sub("max_boxes: 2000000", "max_boxes: 60");
  sub("time_limit: 300", "time_limit: 100000");
  sub("starts: 8", "starts: 2");
  const fs::path dir = scratch("determinism_bound_case");
  write(dir / "case.yaml", text);
  expect_byte_identical("bound", "bound " + (dir / "case.yaml").string() + " --out OUT", {}, {"bounds.json"});
}

TEST(Hardening, SynthesizeTwiceIsByteIdenticalAndOneOrTwoThreadsAgree) {
  const fs::path dir = scratch("determinism_synthesis_cases");
  write(dir / "one.yaml", synthesis_case(1, 4));
  write(dir / "two.yaml", synthesis_case(2, 4));
  expect_byte_identical("synthesize", "synthesize " + (dir / "two.yaml").string() + " --out OUT", {"gains.yaml"},
                        {"synthesis.json"});
  const CommandRun r = run_qcd("synthesize " + (dir / "one.yaml").string() + " --out " + (dir / "one").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j1 = nlohmann::json::parse(slurp(dir / "one/synthesis.json"));
  const nlohmann::json j2 =
      nlohmann::json::parse(slurp(fs::path(QCD_BINARY_DIR) / "test_scratch/hardening_determinism_synthesize/a/synthesis.json"));
  ASSERT_EQ(j1["parameters"].size(), j2["parameters"].size());
  ASSERT_GE(j1["iterations"].size(), 2u) << "the solver must have taken steps for the comparison to mean anything";
  for (const auto& [name, v] : j1["parameters"].items()) {
    const double a = v["final"], b = j2["parameters"][name]["final"];
    EXPECT_LE(std::abs(a - b), 1e-12 * std::max(1.0, std::abs(a))) << name;
  }
  const double c1 = j1["final_cost"], c2 = j2["final_cost"];
  EXPECT_LE(std::abs(c1 - c2), 1e-12 * c1);
}

TEST(Hardening, IdentifyTwiceIsByteIdenticalAndOneOrTwoThreadsAgree) {
  const std::string free = "    c1: {lower: 0.0, upper: 0.5}\n    K_tau: {lower: 0.0001, upper: 0.1}\n";
  const fs::path one = scratch("determinism_identify_one"), two = scratch("determinism_identify_second_log");
  write_synthetic_identification(one, free, 1);
  write_synthetic_identification(two, free, 2);
  expect_byte_identical("identify",
                        "identify " + (one / "case.yaml").string() + " --data " + (one / "log.csv").string() + " --out OUT",
                        {"fit.csv", "vehicle.yaml"}, {"identification.json"});
  const CommandRun r = run_qcd("identify " + (two / "case.yaml").string() + " --data " + (two / "log.csv").string() +
                               " --out " + (two / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j2 = nlohmann::json::parse(slurp(two / "out/identification.json"));
  const nlohmann::json j1 =
      nlohmann::json::parse(slurp(fs::path(QCD_BINARY_DIR) / "test_scratch/hardening_determinism_identify/a/identification.json"));
  for (const char* name : {"c1", "K_tau"}) {
    const double a = j1["parameters"][name]["value"], b = j2["parameters"][name]["value"];
    EXPECT_LE(std::abs(a - b), 1e-12 * std::abs(a)) << name;
    const double sa = j1["parameters"][name]["std"], sb = j2["parameters"][name]["std"];
    EXPECT_LE(std::abs(sa - sb), 1e-12 * std::abs(sa)) << name;
  }
  // Stronger than 1e-12: the segments are evaluated on a fixed thread
  // partition and Ceres sums them on one thread, so the bits do not depend on
  // the thread count.
  EXPECT_EQ(slurp(fs::path(QCD_BINARY_DIR) / "test_scratch/hardening_determinism_identify/a/fit.csv"),
            slurp(two / "out/fit.csv"));
}

// With Ceres' own threaded evaluation two runs on 2 threads differed in the
// 16th digit (per-thread partial sums added in the order the threads finish).
TEST(Hardening, IdentifyOnTwoThreadsTwiceIsByteIdentical) {
  const fs::path two = scratch("determinism_identify_two_twice");
  write_synthetic_identification(two, "    c1: {lower: 0.0, upper: 0.5}\n    K_tau: {lower: 0.0001, upper: 0.1}\n", 2);
  expect_byte_identical("identify_two",
                        "identify " + (two / "case.yaml").string() + " --data " + (two / "log.csv").string() + " --out OUT",
                        {"fit.csv", "vehicle.yaml"}, {"identification.json"});
}

}  // namespace
}  // namespace qcd::app
