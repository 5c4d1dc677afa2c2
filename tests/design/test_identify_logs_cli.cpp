// `qcd identify` on several flights (issue 18): a joint case of two
// synthetic logs of one vehicle, each with its own torque bias and the
// second with its own thrust scale (a weaker battery), held-out data
// predicted, and the case errors of the `logs` and `validation` keys.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/design/test_identify_synthetic.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;
using qcd::testing::CommandRun;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const Vec3<double> kBiasA(1.0e-5, -2.0e-5, 0.0), kBiasB(-1.5e-5, 1.0e-5, 4.0e-6);
constexpr double kScaleB = 0.95;

class JointCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = qcd::testing::fresh_dir(std::string("identify_logs/") +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const QuadParams truth = test::synthetic_truth();
    test::SyntheticOptions so;
    so.duration = 3.0;
    so.sigma_gyro = 0.01;
    so.sigma_acc = 0.1;
    so.substeps = 2;
    so.torque_bias = kBiasA;
    std::ofstream(dir_ + "/a.csv") << test::synthetic_csv(test::synthetic_log(truth, so));
    // Flight B: the same vehicle on a weaker battery (every rotor's thrust × 0.95), another torque bias.
    QuadParams weak = truth;
    weak.actuator.c0 *= kScaleB;
    weak.actuator.c1 *= kScaleB;
    weak.actuator.c2 *= kScaleB;
    so.seed = 2;
    so.torque_bias = kBiasB;
    std::ofstream(dir_ + "/b.csv") << test::synthetic_csv(test::synthetic_log(weak, so));
  }

  /// The joint case; `extra_a` goes into log a's entry, `validation` replaces the default one.
  std::string joint_case(const std::string& extra_a = "", const std::string& validation = kValidation) const {
    const QuadParams p = test::synthetic_truth();
    std::ostringstream y;
    y.precision(17);
    y << "name: joint\nvehicle:\n  preset: crazyflie2\n  Jxx: " << p.Jxx << "\n  Jyy: " << p.Jyy << "\n  Jzz: " << p.Jzz
      << "\n  Jr: " << p.Jr << "\n  actuator: {kind: command, motor_lag: " << p.actuator.motor_lag << ", c0: " << p.actuator.c0
      << ", c1: " << p.actuator.c1 << ", c2: " << p.actuator.c2 << "}\n  rotors:\n";
    for (const auto& r : p.layout.rotors)
      y << "    - {position: [" << r.position(0) << ", " << r.position(1) << ", 0], spin: " << r.spin << "}\n";
    y << "  yaw_per_thrust: " << p.layout.yaw_per_thrust << "\n";
    const std::string bias = "        tau_bx: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}\n"
                             "        tau_by: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}\n"
                             "        tau_bz: {initial: 0.0, lower: -1.0e-3, upper: 1.0e-3}\n";
    y << "identification:\n  max_iterations: 30\n  logs:\n"
      << "    - name: A\n      file: a.csv\n      windows: [[10.0, 12.0]]\n      free:\n" << bias << extra_a
      << "    - name: B\n      file: b.csv\n      windows: [[10.0, 12.0]]\n      free:\n" << bias
      << "        thrust_scale: {initial: 1.0, lower: 0.5, upper: 2.0}\n"
      << validation << "  free:\n    T_m: {}\n    c1: {}\n    c2: {}\n    Jxx: {}\n    Jyy: {}\n    K_tau: {}\n";
    return y.str();
  }
  CommandRun run(const std::string& case_text, const std::string& flags = "") {
    std::ofstream(dir_ + "/case.yaml") << case_text;
    return run_qcd("identify " + dir_ + "/case.yaml --out " + dir_ + "/out" + flags);
  }
  void expect_bad(const CommandRun& r, const std::string& piece, const std::string& names) {
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(piece), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(names), std::string::npos) << "must name " << names << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir_ + "/out/identification.json")) << "no partial output on bad input";
  }
  static constexpr const char* kValidation =
      "  validation:\n    horizon: 0.05\n    reference: crazyflie2\n    logs:\n"
      "      - {log: A, windows: [[12.0, 13.0]]}\n      - {log: B, windows: [[12.0, 13.0]]}\n";
  std::string dir_;
};

TEST_F(JointCli, SharedVehicleAndEachFlightsOwnTermsAreRecoveredAndHeldOutDataPredicted) {
  const CommandRun r = run(joint_case());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir_ + "/out/identification.json"));
  const auto& p = j["parameters"];
  const QuadParams truth = test::synthetic_truth();
  const auto near = [&](const std::string& name, double v) {
    const double x = p[name]["value"].get<double>(), sd = p[name]["std"].get<double>();
    EXPECT_LT(std::abs(x - v), 4.0 * sd) << name << " = " << x << " +- " << sd << ", truth " << v;
  };
  near("Jxx", truth.Jxx);
  near("Jyy", truth.Jyy);
  near("K_tau", truth.layout.yaw_per_thrust);
  near("T_m", truth.actuator.motor_lag);
  near("thrust_scale[B]", kScaleB);
  const char* axes[3] = {"tau_bx", "tau_by", "tau_bz"};
  for (int a = 0; a < 3; ++a) {
    near(std::string(axes[a]) + "[A]", kBiasA(a));
    near(std::string(axes[a]) + "[B]", kBiasB(a));
  }
  ASSERT_EQ(j["logs"].size(), 2u);
  EXPECT_EQ(j["logs"][1]["name"], "B");
  EXPECT_NEAR(j["logs"][1]["model_terms"]["thrust_scale"].get<double>(), p["thrust_scale[B]"]["value"].get<double>(), 0.0);
  // Held-out windows: the fitted set predicts the rates far better than
  // holding them, and better than the preset (another vehicle).
  ASSERT_EQ(j["validation"].size(), 2u);
  for (const auto& v : j["validation"]) {
    EXPECT_GT(v["horizons"].get<long>(), 5) << v.dump();
    for (const char* sig : {"gyro_x", "gyro_y", "gyro_z"}) {
      const double fit = v["rms"]["fitted"][sig], hold = v["rms"]["hold"][sig], preset = v["rms"]["crazyflie2"][sig];
      EXPECT_LT(fit, 0.5 * hold) << sig << " " << v.dump();
      EXPECT_LT(fit, preset) << sig << " " << v.dump();
      // The noise floor: √2 σ of the measured start rate.
      EXPECT_LT(fit, 2.0 * std::sqrt(2.0) * 0.01) << sig;
    }
  }
  EXPECT_NE(r.output.find("validation A (held-out windows)"), std::string::npos) << r.output;
  EXPECT_NE(slurp(dir_ + "/out/report.md").find("Prediction on data not fitted"), std::string::npos);
}

TEST_F(JointCli, ValidateFlagAddsAWholeLog) {
  const CommandRun r = run(joint_case("", ""), " --validate " + dir_ + "/b.csv");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir_ + "/out/identification.json"));
  ASSERT_EQ(j["validation"].size(), 1u);
  EXPECT_EQ(j["validation"][0]["name"], "b");
}

TEST_F(JointCli, BadLogsAndValidationKeys) {
  expect_bad(run(joint_case(), " --data " + dir_ + "/a.csv"), "give the logs there or --data, not both", "identification.logs");
  expect_bad(run(joint_case("        Jxx: {}\n")), "model terms only", "logs[0].free");
  std::string missing = joint_case();
  missing.replace(missing.find("file: a.csv"), 11, "file: nowhere.csv");
  expect_bad(run(missing), "no such file", "logs[0].file");
  expect_bad(run(joint_case("", "  validation:\n    logs:\n      - {log: C, windows: [[12.0, 13.0]]}\n")),
             "the name of a log under identification.logs (A, B)", "validation.logs[0].log");
  expect_bad(run(joint_case("", "  validation:\n    logs:\n      - {log: A, windows: [[11.5, 13.0]]}\n")),
             "overlaps [10, 12]", "validation.logs[0].windows");
  std::string twice = joint_case();
  twice.replace(twice.find("name: B"), 7, "name: A");
  expect_bad(run(twice), "a name no other log has", "logs[1].name");
  std::ofstream(dir_ + "/single.yaml") << "name: s\nvehicle: {preset: crazyflie2}\nidentification:\n  free: {K_tau: {}}\n";
  const CommandRun none = run_qcd("identify " + dir_ + "/single.yaml --out " + dir_ + "/out");
  EXPECT_EQ(none.status, 2) << none.output;
  EXPECT_NE(none.output.find("--data LOG.csv is required"), std::string::npos) << none.output;
}

// The shipped joint case on the real logs: converges, every log gives
// segments, and on log15's held-out windows (roll/pitch excitation) the fitted
// set predicts the rates better than holding them and better than the preset.
// On log10's held-out hover it predicts roll and pitch worse than hold (the
// unexplained torques there rival the commanded ones: see the excitation
// table): printed, not asserted either way.
TEST(JointCrazyflie, ShippedCaseConvergesAndPredictsTheExcitationFlightBetterThanHold) {
  const std::string dir = qcd::testing::fresh_dir("identify_logs/shipped");
  const CommandRun r = run_qcd("identify " + std::string(QCD_SOURCE_DIR) + "/cases/identify/crazyflie_joint.yaml --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(dir + "/identification.json"));
  EXPECT_EQ(j["termination"], "CONVERGENCE");
  ASSERT_EQ(j["validation"].size(), 2u);
  for (const auto& v : j["validation"]) {
    std::printf("%s: %ld horizons;", v["name"].get<std::string>().c_str(), v["horizons"].get<long>());
    for (const char* set : {"fitted", "hold", "crazyflie2"})
      std::printf(" %s p %.3f q %.3f r %.3f sf %.3f;", set, v["rms"][set]["gyro_x"].get<double>(),
                  v["rms"][set]["gyro_y"].get<double>(), v["rms"][set]["gyro_z"].get<double>(),
                  v["rms"][set]["specific_force_z"].get<double>());
    std::printf("\n");
  }
  const auto& log15 = j["validation"][1]["rms"];
  for (const char* sig : {"gyro_x", "gyro_y"}) {
    EXPECT_LT(log15["fitted"][sig].get<double>(), log15["hold"][sig].get<double>()) << sig;
    EXPECT_LT(log15["fitted"][sig].get<double>(), log15["crazyflie2"][sig].get<double>()) << sig;
  }
  // The bootstrap intervals hold the estimate and are wider than the Gauss-Newton ones (correlated residuals).
  const auto& jxx = j["parameters"]["Jxx"];
  EXPECT_LT(jxx["bootstrap_ci95"][0].get<double>(), jxx["value"].get<double>());
  EXPECT_GT(jxx["bootstrap_ci95"][1].get<double>(), jxx["value"].get<double>());
  EXPECT_GT(jxx["bootstrap_std"].get<double>(), jxx["std"].get<double>());
}

}  // namespace
}  // namespace qcd::app
