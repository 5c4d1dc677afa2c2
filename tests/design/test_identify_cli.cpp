// `qcd identify` end to end (issue 6): the real Crazyflie log window kept in
// data/crazyflie, small synthetic logs written as CSV, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/csv.hpp"
#include "app/vehicle_file.hpp"
#include "app/yaml_reader.hpp"
#include "verify/certify.hpp"
#include "tests/design/test_identify_synthetic.hpp"
#include "tests/support/run_qcd.hpp"
#include "tests/support/files.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;

using qcd::testing::CommandRun;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

std::string scratch(const std::string& name) { return qcd::testing::fresh_dir("identify/" + name); }

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

const std::string kSource = QCD_SOURCE_DIR;
const std::string kLogCsv = kSource + "/data/crazyflie/log10_30_66.csv";

// ---------------------------------------------------------------- the real log

class RealLog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // ctest runs each test of this suite in its own process, in parallel:
    // one output directory per process, removed at the end.
    out_ = new std::string(scratch("crazyflie_" + std::to_string(::getpid())));
    run_ = new CommandRun(run_qcd("identify " + kSource + "/cases/identify/crazyflie_log10_test.yaml --data " + kLogCsv +
                                  " --out " + *out_));
    if (run_->status == 0) json_ = new nlohmann::json(nlohmann::json::parse(slurp(*out_ + "/identification.json")));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*out_);
    delete out_;
    delete run_;
    delete json_;
  }
  static double value(const std::string& name) { return (*json_)["parameters"][name]["value"].get<double>(); }
  static std::string* out_;
  static CommandRun* run_;
  static nlohmann::json* json_;
};
std::string* RealLog::out_ = nullptr;
CommandRun* RealLog::run_ = nullptr;
nlohmann::json* RealLog::json_ = nullptr;

TEST_F(RealLog, RunsAndWritesTheSpecFormat) {
  ASSERT_EQ(run_->status, 0) << run_->output;
  ASSERT_TRUE(json_);
  const auto& j = *json_;
  for (const char* key : {"parameters", "rms_residual", "segments", "seconds"}) EXPECT_TRUE(j.contains(key)) << key;
  for (const auto& [name, p] : j["parameters"].items()) {
    for (const char* key : {"value", "std", "ci95", "identifiable"}) EXPECT_TRUE(p.contains(key)) << name << "." << key;
    if (p["identifiable"].get<bool>()) {
      const double v = p["value"], lo = p["ci95"][0], hi = p["ci95"][1], sd = p["std"];
      EXPECT_LT(lo, v);
      EXPECT_GT(hi, v);
      EXPECT_NEAR(hi - lo, 2 * 1.959963984540054 * sd, 1e-9 * (hi - lo));
    }
  }
  EXPECT_NE(j["linear_solver"].get<std::string>().find("SUITE_SPARSE"), std::string::npos);
  EXPECT_GT(j["segments"].get<int>(), 20);
  std::printf("real log: %s", run_->output.substr(run_->output.find("identification ")).c_str());
}

TEST_F(RealLog, MotorLagIsPositiveAndBelowHalfASecond) {
  ASSERT_TRUE(json_);
  const double tm = value("T_m");
  std::printf("fitted T_m = %.5f s (std %.2g)\n", tm, (*json_)["parameters"]["T_m"]["std"].get<double>());
  EXPECT_GT(tm, 0.0);
  EXPECT_LT(tm, 0.5);
  EXPECT_TRUE((*json_)["parameters"]["T_m"]["identifiable"].get<bool>());
}

TEST_F(RealLog, HoverCommandLiesInTheRangeTheLogHoldsWhileHovering) {
  ASSERT_TRUE(json_);
  const double c0 = value("c0"), c1 = value("c1"), c2 = value("c2"), m = 0.027, g = 9.81;
  // 4 (c0 + c1 u + c2 u²) = m g.
  const double u_hover = (std::sqrt(c1 * c1 - 4 * c2 * (c0 - m * g / 4)) - c1) / (2 * c2);
  // The commands the log holds while hovering, straight from the CSV: motors
  // on, |a_z − g| < 1 m/s², |ω| < 0.5 rad/s, inside the case's window.
  const CsvTable t = read_csv(kLogCsv);
  const auto time = t.column("time_s"), az = t.column("acc_z_mps2");
  const auto gx = t.column("gyro_x_radps"), gy = t.column("gyro_y_radps"), gz = t.column("gyro_z_radps");
  const auto m1 = t.column("motor_m1_pwm"), m2 = t.column("motor_m2_pwm"), m3 = t.column("motor_m3_pwm"),
             m4 = t.column("motor_m4_pwm");
  std::vector<double> u;
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (time[k] < 38.0 || time[k] > 48.0 || std::min({m1[k], m2[k], m3[k], m4[k]}) <= 0.0) continue;
    if (std::abs(az[k] - g) < 1.0 && std::sqrt(gx[k] * gx[k] + gy[k] * gy[k] + gz[k] * gz[k]) < 0.5)
      u.push_back((m1[k] + m2[k] + m3[k] + m4[k]) / 4.0 / 65536.0);
  }
  ASSERT_GT(u.size(), 100u);
  std::sort(u.begin(), u.end());
  const double lo = u[u.size() * 5 / 100], hi = u[u.size() * 95 / 100];
  const double rms = (*json_)["signals"]["specific_force_z"]["rms"].get<double>();
  std::printf("hover command implied by the fit: %.4f; log while hovering: [%.4f, %.4f] (5-95 %%, %zu samples)\n",
              u_hover, lo, hi, u.size());
  std::printf("RMS specific-force residual of the fit over the window: %.4f m/s^2\n", rms);
  EXPECT_GE(u_hover, lo);
  EXPECT_LE(u_hover, hi);
  // The fit explains the thrust: its residual is well below the spread of the measured specific force.
  double mean = 0.0, var = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < time.size(); ++k)
    if (time[k] >= 38.0 && time[k] <= 48.0) { mean += az[k]; ++n; }
  mean /= n;
  for (std::size_t k = 0; k < time.size(); ++k)
    if (time[k] >= 38.0 && time[k] <= 48.0) var += (az[k] - mean) * (az[k] - mean);
  std::printf("std of the measured specific force over the window: %.4f m/s^2\n", std::sqrt(var / n));
  EXPECT_LT(rms, 0.5 * std::sqrt(var / n));
}

TEST_F(RealLog, WritesALoadableVehicleAndAReport) {
  ASSERT_TRUE(json_);
  const YamlReader root = YamlReader::open(*out_ + "/vehicle.yaml");
  const QuadParams p = read_vehicle(root, "vehicle");
  EXPECT_EQ(p.actuator.kind, ActuatorKind::command);
  EXPECT_DOUBLE_EQ(p.actuator.motor_lag, value("T_m"));
  EXPECT_DOUBLE_EQ(p.actuator.c2, value("c2"));
  EXPECT_DOUBLE_EQ(p.Jxx, value("Jxx"));
  EXPECT_DOUBLE_EQ(p.layout.yaw_per_thrust, value("K_tau"));
  EXPECT_EQ(p.layout.rotors[0].spin, -1);
  const std::string md = slurp(*out_ + "/report.md");
  EXPECT_NE(md.find("Parameters"), std::string::npos);
  EXPECT_NE(md.find("Foerster 2015"), std::string::npos);
  EXPECT_TRUE(fs::exists(*out_ + "/index.html"));
  EXPECT_TRUE(fs::exists(*out_ + "/fit.csv"));
  if (md.find("gnuplot not found") == std::string::npos) {
    EXPECT_TRUE(fs::exists(*out_ + "/gyro_x_w1.svg"));
    EXPECT_TRUE(fs::exists(*out_ + "/specific_force_z_w1.svg"));
  }
  // SPEC §14: its uncertainty box is the identification's 95 % intervals of the parameters certify boxes over.
  const VehicleFile file = read_vehicle_file(*out_ + "/vehicle.yaml");
  int boxed = 0;
  for (const auto& [name, q] : (*json_)["parameters"].items()) {
    const bool interval = q["ci95"].is_array() && verify::param_index(name) >= 0;
    const auto it = std::find_if(file.uncertainty.begin(), file.uncertainty.end(),
                                 [&](const UncertaintyRange& u) { return u.name == name; });
    EXPECT_EQ(it != file.uncertainty.end(), interval) << name;
    if (it == file.uncertainty.end() || !interval) continue;
    EXPECT_EQ(it->lower, q["ci95"][0].get<double>()) << name;
    EXPECT_EQ(it->upper, q["ci95"][1].get<double>()) << name;
    ++boxed;
  }
  EXPECT_GE(boxed, 1);
  // Another command loads it by path (`vehicle: vehicle.yaml`, relative to the case): `qcd simulate` of an
  // open-loop hover of the identified vehicle.
  const std::string sim_case = *out_ + "/hover_identified.yaml";
  write(sim_case, "name: hover_identified\nvehicle: vehicle.yaml\nduration: 0.5\ndt_ctrl: 0.001\nsubsteps: 1\n"
                  "controller: open_loop\ninputs:\n  constant: {u_z: " + std::to_string(p.m * p.g) + "}\n");
  const CommandRun sim = run_qcd("simulate " + sim_case + " --out " + *out_ + "/sim");
  EXPECT_EQ(sim.status, 0) << sim.output;
  EXPECT_TRUE(fs::exists(*out_ + "/sim/trajectory.csv"));
}

TEST_F(RealLog, FitConvergesAndReportsTheModelTerms) {
  ASSERT_TRUE(json_);
  const auto& j = *json_;
  std::printf("termination %s after %d iterations; %s\n", j["termination"].get<std::string>().c_str(),
              j["iterations"].get<int>(), j["message"].get<std::string>().c_str());
  // Fitted against the crazyflie2 preset (Foerster 2015 inertias, firmware thrustToTorque).
  const QuadParams ref = crazyflie2_params();
  std::printf("Jxx %.4g (Foerster %.4g), Jyy %.4g (Foerster %.4g), K_tau %.4g (firmware %.4g), T_m %.4g s, delay %.4g s\n",
              value("Jxx"), ref.Jxx, value("Jyy"), ref.Jyy, value("K_tau"), ref.layout.yaw_per_thrust, value("T_m"),
              value("delay"));
  for (const char* sig : {"gyro_x", "gyro_y", "gyro_z", "specific_force_z"})
    std::printf("  %s: RMS residual %.4g (whitening sigma %.4g)\n", sig, j["signals"][sig]["rms"].get<double>(),
                j["signals"][sig]["noise_sigma"].get<double>());
  EXPECT_EQ(j["termination"].get<std::string>(), "CONVERGENCE");
  ASSERT_TRUE(j["model_terms"]["torque_bias"].is_array());
  EXPECT_DOUBLE_EQ(j["model_terms"]["delay"].get<double>(), value("delay"));
  EXPECT_DOUBLE_EQ(j["model_terms"]["torque_bias"][1].get<double>(), value("tau_by"));
}

// ---------------------------------------------------------------- synthetic CSV logs


std::string synthetic_case(const std::string& free, const std::string& windows = "[[10.0, 11.2]]") {
  const QuadParams p = test::synthetic_truth();
  std::ostringstream y;
  y.precision(17);
  y << "name: synthetic\nvehicle:\n  preset: crazyflie2\n  Jxx: " << p.Jxx << "\n  Jyy: " << p.Jyy << "\n  Jzz: " << p.Jzz
    << "\n  Jr: 0\n  actuator: {kind: command, motor_lag: " << p.actuator.motor_lag << ", c0: " << p.actuator.c0
    << ", c1: " << p.actuator.c1 << ", c2: " << p.actuator.c2 << "}\n";
  y << "  rotors:\n";
  for (const auto& r : p.layout.rotors)
    y << "    - {position: [" << r.position(0) << ", " << r.position(1) << ", 0], spin: " << r.spin << "}\n";
  y << "  yaw_per_thrust: " << p.layout.yaw_per_thrust << "\n";
  y << "identification:\n  windows: " << windows << "\n  max_iterations: 15\n  free:\n" << free;
  return y.str();
}

class SyntheticCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    QuadParams truth = test::synthetic_truth();
    truth.Jr = 0.0;
    test::SyntheticOptions so;
    so.duration = 1.2;
    so.roll_pitch_rate = 0.0;  // yaw only: Jxx gets no excitation
    so.substeps = 4;
    so.sigma_gyro = 0.01;
    so.sigma_acc = 0.1;
    so.gaps = {0.6};
    so.cutoffs = {};
    csv_text_ = test::synthetic_csv(test::synthetic_log(truth, so));
    csv_ = dir_ + "/log.csv";
    write(csv_, csv_text_);
  }
  CommandRun identify(const std::string& case_text, const std::string& csv) {
    write(dir_ + "/case.yaml", case_text);
    return run_qcd("identify " + dir_ + "/case.yaml --data " + csv + " --out " + dir_ + "/out");
  }
  void expect_bad(const CommandRun& r, const std::string& piece, const std::string& names) {
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(piece), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << "must name " << names << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir_ + "/out/identification.json")) << "no partial output on bad input";
  }
  std::string dir_, csv_, csv_text_;
};

TEST_F(SyntheticCli, ParameterTheDataCannotInformIsReportedNotFatal) {
  const CommandRun r = identify(synthetic_case("    K_tau: {lower: 0.0001, upper: 0.1}\n    Jxx: {lower: 1.0e-7, upper: 1.0e-3}\n"), csv_);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir_ + "/out/identification.json"));
  EXPECT_FALSE(j["parameters"]["Jxx"]["identifiable"].get<bool>());
  EXPECT_TRUE(j["parameters"]["Jxx"]["std"].is_null());
  EXPECT_TRUE(j["parameters"]["Jxx"]["ci95"].is_null());
  EXPECT_TRUE(j["parameters"]["K_tau"]["identifiable"].get<bool>());
  const double k = j["parameters"]["K_tau"]["value"], sd = j["parameters"]["K_tau"]["std"];
  EXPECT_LT(std::abs(k - test::synthetic_truth().layout.yaw_per_thrust), 3.0 * sd);
  EXPECT_NE(slurp(dir_ + "/out/report.md").find("Jxx is not informed by the data"), std::string::npos);
}

TEST_F(SyntheticCli, AMotorLagLeftAtThePresetsGuessIsWarnedOf) {
  // The case's vehicle gives motor_lag: no warning. Without it (the preset's
  // 20 ms guess) and T_m not free, the dominant actuator term is a guess.
  const CommandRun given = identify(synthetic_case("    K_tau: {}\n"), csv_);
  ASSERT_EQ(given.status, 0) << given.output;
  EXPECT_EQ(given.output.find("T_m is held at"), std::string::npos) << given.output;
  std::string text = synthetic_case("    K_tau: {}\n");
  const std::size_t at = text.find("motor_lag: ");
  text.erase(at, text.find(',', at) + 2 - at);
  const CommandRun guessed = identify(text, csv_);
  ASSERT_EQ(guessed.status, 0) << guessed.output;
  EXPECT_NE(guessed.output.find("WARNING: T_m is held at 0.02 s, the vehicle preset's guess"), std::string::npos)
      << guessed.output;
  EXPECT_NE(slurp(dir_ + "/out/identification.json").find("T_m is held at 0.02 s"), std::string::npos);
}

TEST_F(SyntheticCli, MissingColumn) {
  std::string text = csv_text_;
  // Drop gyro_z: rename the header field so the mapping cannot find it.
  text.replace(text.find("gyro_z_radps"), 12, "gyro_w_radps");
  write(dir_ + "/missing.csv", text);
  expect_bad(identify(synthetic_case("    K_tau: {}\n"), dir_ + "/missing.csv"), "missing column 'gyro_z_radps'", "missing.csv");
}

TEST_F(SyntheticCli, NonMonotonicTime) {
  std::istringstream in(csv_text_);
  std::string header, a, b, rest;
  std::getline(in, header);
  std::ostringstream out;
  out << header << "\n";
  for (int i = 0; i < 50; ++i) { std::getline(in, a); out << a << "\n"; }
  std::getline(in, a);
  std::getline(in, b);
  out << b << "\n" << a << "\n" << in.rdbuf();
  write(dir_ + "/swapped.csv", out.str());
  expect_bad(identify(synthetic_case("    K_tau: {}\n"), dir_ + "/swapped.csv"), "must increase strictly", "swapped.csv");
}

TEST_F(SyntheticCli, NanRow) {
  std::string text = csv_text_;
  const std::size_t line = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);  // after the 2nd data row
  const std::size_t comma = text.find(',', line);
  text.replace(line + 1, comma - line - 1, "nan");
  write(dir_ + "/nan.csv", text);
  expect_bad(identify(synthetic_case("    K_tau: {}\n"), dir_ + "/nan.csv"), "nan", "nan.csv");
}

TEST_F(SyntheticCli, WindowOutsideTheLog) {
  expect_bad(identify(synthetic_case("    K_tau: {}\n", "[[100.0, 110.0]]"), csv_), "lies outside the log", "windows");
}

TEST_F(SyntheticCli, UnknownParameterAndBadBounds) {
  expect_bad(identify(synthetic_case("    K_mu: {}\n"), csv_), "K_mu", "free");
  expect_bad(identify(synthetic_case("    T_m: {initial: 0.7, lower: 0.001, upper: 0.5}\n"), csv_), "within [lower, upper]",
             "initial");
}

TEST_F(SyntheticCli, BadModelTermsAndNoiseSettings) {
  expect_bad(identify(synthetic_case("    delay: {initial: 0.0, lower: -0.01, upper: 0.05}\n"), csv_), "a delay bound >= 0",
             "lower");
  std::string with_noise = synthetic_case("    K_tau: {}\n");
  with_noise.insert(with_noise.find("  free:"), "  noise: {method: guess}\n");
  expect_bad(identify(with_noise, csv_), "sensor (second differences) or residuals", "method");
  std::string with_model = synthetic_case("    K_tau: {}\n");
  with_model.insert(with_model.find("  free:"), "  model: {torque_bias: [0.0, 1.0e-5]}\n");
  expect_bad(identify(with_model, csv_), "torque_bias", "3");
}

TEST_F(SyntheticCli, WindowWithMotorsOffOnly) {
  // Commands all zero: no segment can be cut; a clear message, exit 2.
  std::istringstream in(csv_text_);
  std::string line;
  std::getline(in, line);
  std::ostringstream out;
  out << line << "\n";
  while (std::getline(in, line)) {
    for (int i = 0; i < 4; ++i) line = line.substr(0, line.rfind(','));
    out << line << ",0,0,0,0\n";
  }
  write(dir_ + "/off.csv", out.str());
  expect_bad(identify(synthetic_case("    K_tau: {}\n"), dir_ + "/off.csv"), "no run of at least", "windows");
}

// Issue 20: the segments' runs are items of the one parallel loop, so one and
// two threads identify the same vehicle bit for bit on the real log.
TEST(IdentifyCli, OneOrTwoThreadsGiveTheSameIdentification) {
  const std::string dir = scratch("threads");
  const std::string base = slurp(kSource + "/cases/identify/crazyflie_log10_test.yaml");
  ASSERT_NE(base.find("  threads: 2\n"), std::string::npos);
  std::string files[2][3];
  for (int t = 1; t <= 2; ++t) {
    std::string text = base;
    text.replace(text.find("  threads: 2\n"), 13, "  threads: " + std::to_string(t) + "\n");
    std::ofstream(dir + "/case.yaml") << text;
    const std::string out = dir + "/t" + std::to_string(t);
    const CommandRun r = run_qcd("identify " + dir + "/case.yaml --data " + kLogCsv + " --out " + out);
    ASSERT_EQ(r.status, 0) << r.output;
    nlohmann::json j = nlohmann::json::parse(slurp(out + "/identification.json"));
    const std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& v) {  // wall-clock fields
      if (v.is_object()) {
        for (const char* key : {"seconds", "wall_seconds"}) v.erase(key);
        for (auto& [k, x] : v.items()) strip(x);
      } else if (v.is_array()) {
        for (auto& x : v) strip(x);
      }
    };
    strip(j);
    files[t - 1][0] = j.dump();
    files[t - 1][1] = slurp(out + "/vehicle.yaml");
    files[t - 1][2] = slurp(out + "/fit.csv");
  }
  for (int k = 0; k < 3; ++k) EXPECT_EQ(files[0][k], files[1][k]) << k;
}

}  // namespace
}  // namespace qcd::app
