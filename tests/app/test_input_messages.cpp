// Bad input gives one message naming the file, line and key, exit status 2,
// and no output (STYLE "Errors"), through the real `qcd` binary: a key given
// twice, a misspelt key next to the required one it misspells, an empty
// parameter box, a referenced file that does not exist, and a box of
// inertias that holds no physical vehicle. Each expected message is written
// from the case text the test wrote (its lines and columns), not from the code.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

namespace fs = std::filesystem;
using qcd::testing::CommandRun;
using qcd::testing::run_qcd;

class InputMessages : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = qcd::testing::fresh_dir(std::string("input_messages/") +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }

  /// Writes case.yaml and runs `qcd COMMAND case.yaml --out DIR/out`.
  CommandRun run(const std::string& command, const std::string& text) {
    std::ofstream(path()) << text;
    return run_qcd(command + " " + path() + " --out " + out());
  }

  /// Exit status 2, exactly one line "qcd: error: <case.yaml>:<message>", and no output folder.
  void expect_refused(const CommandRun& r, const std::string& message) const {
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(r.output, "qcd: error: " + path() + ":" + message + "\n");
    EXPECT_FALSE(fs::exists(out())) << "nothing is written on bad input";
  }

  std::string path() const { return dir_ + "/case.yaml"; }
  std::string out() const { return dir_ + "/out"; }
  std::string abs(const std::string& name) const { return fs::absolute(fs::path(dir_) / name).lexically_normal().string(); }

  std::string dir_;
};

/// A closed-loop case over the attitude channels with a certify section
/// whose parameter box is `parameters` (the box is on line 19).
std::string certify_case(const std::string& parameters) {
  return "name: small\n"                                                        // 1
         "vehicle: paper\n"                                                     // 2
         "duration: 2.0\n"                                                      // 3
         "dt_ctrl: 0.001\n"                                                     // 4
         "controller:\n"                                                        // 5
         "  type: pfoid_smc_bs\n"                                               // 6
         "  nominal_vehicle: paper\n"                                           // 7
         "trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1]}\n"           // 8
         "disturbances: {aero_amplitude: 1.0, sensor_amplitude: 1.0, external_scale: 1, seed: 1}\n"  // 9
         "bound:\n"                                                             // 10
         "  horizon: 15.0\n"                                                    // 11
         "  disturbances: {s_en: 1.0, A_ae: 1.0, A_sn: 1.0}\n"                  // 12
         "  inputs: {u_phi: [-2, 2], u_theta: [-2, 2], u_psi: [-0.2, 0.2]}\n"   // 13
         "  options: {ipopt: {starts: 2}}\n"                                    // 14
         "certify:\n"                                                           // 15
         "  channels: [phi, theta, psi]\n"                                      // 16
         "  width_limit: 0.25\n"                                                // 17
         "  falsification: {points: 0}\n"                                       // 18
         "  parameters: " + parameters + "\n";                                  // 19
}

TEST_F(InputMessages, DuplicateKeyNamesBothLines) {
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"
                     "duration: 10\n"),
                 "4:1: duplicate key 'duration' (first at line 2)");
  // Inside a mapping on one line: the key path, and the first one's column.
  expect_refused(run("simulate",
                     "vehicle: {preset: paper, m: 1.2, m: 1.3}\n"
                     "duration: 1\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"),
                 "1:34: duplicate key 'vehicle.m' (first at line 1, column 26)");
  // In an entry of a list, the first duplicate in the text is the one named.
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "controller: pfoid_smc_bs\n"
                     "trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1]}\n"
                     "requirements:\n"
                     "  - name: tilt\n"
                     "    formula: \"always(tilt <= 0.5)\"\n"
                     "    name: tilt2\n"
                     "duration: 2\n"),
                 "8:5: duplicate key 'requirements[0].name' (first at line 6)");
  // In a file the case refers to (a vehicle file): that file and its lines.
  std::ofstream(dir_ + "/vehicle.yaml") << "vehicle:\n  preset: paper\n  m: 1.2\n  m: 1.3\n";
  const CommandRun r = run("simulate",
                           "vehicle: vehicle.yaml\n"
                           "duration: 1\n"
                           "inputs: {constant: [10.976, 0, 0, 0]}\n");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output, "qcd: error: " + dir_ + "/vehicle.yaml:4:3: duplicate key 'vehicle.m' (first at line 3)\n");
  EXPECT_FALSE(fs::exists(out()));
}

TEST_F(InputMessages, MisspeltRequiredKeyIsNamedWithTheKeyItMisspells) {
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"
                     "durration: 10\n"),
                 "3:1: unknown key 'durration' (did you mean 'duration'?)");
  // An unknown key beside everything required: the closest key that was asked for.
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "dt_ctlr: 0.001\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"),
                 "3:1: unknown key 'dt_ctlr' (did you mean 'dt_ctrl'?)");
  // Nested: the key path of the misspelt key, the suggestion as it is written in its mapping.
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"
                     "limits: {position_eror: 5}\n"),
                 "4:10: unknown key 'limits.position_eror' (did you mean 'position_error'?)");
  // Nothing close: the plain message.
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "inputs: {constant: [10.976, 0, 0, 0]}\n"
                     "colour: red\n"),
                 "4:1: unknown key 'colour' (misspelt? unknown keys are errors, not ignored)");
}

TEST_F(InputMessages, EmptyParameterBoxIsRefusedAndTheNominalPointIsAskedForByName) {
  expect_refused(run("certify", certify_case("{}")),
                 "19:15: key 'certify.parameters': expected at least one parameter range (e.g. {m: {relative: "
                 "0.2}}); to certify the nominal point alone write 'parameters: nominal', found an empty mapping {}");
  expect_refused(run("certify", certify_case("nominl")),
                 "19:15: key 'certify.parameters': expected a mapping of parameter ranges (e.g. {m: {relative: "
                 "0.2}}) or 'nominal', found 'nominl'");
  // Asked for by name, the nominal point is certified alone: one box, no parameter given a range.
  const CommandRun r = run("certify", certify_case("nominal"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto cert = nlohmann::json::parse(qcd::testing::slurp(out() + "/certificate.json"));
  EXPECT_EQ(cert["boxes"].size(), 1u);
  EXPECT_TRUE(cert["inputs"]["box_lower"].empty()) << cert["inputs"].dump();
  EXPECT_TRUE(cert["inputs"]["box_upper"].empty()) << cert["inputs"].dump();
}

TEST_F(InputMessages, EmptyBoundParameterBoxIsRefused) {
  expect_refused(run("bound",
                     "vehicle: paper\n"
                     "bound:\n"
                     "  horizon: 1.0\n"
                     "  parameters: {}\n"),
                 "4:15: key 'bound.parameters': expected at least one parameter range (e.g. {m: {relative: 0.2}}); to "
                 "bound the nominal vehicle alone write 'parameters: nominal', found an empty mapping {}");
}

TEST_F(InputMessages, MissingInputsCsvNamesTheCaseLineAndKey) {
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "inputs:\n"
                     "  csv: missing.csv\n"),
                 "4:8: key 'inputs.csv': expected an existing CSV file (relative to the case), found 'missing.csv' "
                 "(no such file: " + abs("missing.csv") + ")");
}

TEST_F(InputMessages, MissingSplineCsvNamesTheCaseLineAndKey) {
  expect_refused(run("simulate",
                     "vehicle: paper\n"
                     "duration: 1\n"
                     "controller: pfoid_smc_bs\n"
                     "trajectory:\n"
                     "  type: spline\n"
                     "  csv: waypoints/path.csv\n"),
                 "6:8: key 'trajectory.csv': expected an existing CSV file (relative to the case), found "
                 "'waypoints/path.csv' (no such file: " + abs("waypoints/path.csv") + ")");
}

TEST_F(InputMessages, MissingFlightLogNamesTheCaseLineAndKey) {
  expect_refused(run("identify",
                     "name: s\n"
                     "vehicle: {preset: crazyflie2}\n"
                     "identification:\n"
                     "  free: {K_tau: {}}\n"
                     "  logs:\n"
                     "    - name: A\n"
                     "      file: ../flight.csv\n"
                     "      windows: [[10.0, 12.0]]\n"),
                 "7:13: key 'identification.logs[0].file': expected an existing CSV flight log (relative to the case), "
                 "found '../flight.csv' (no such file: " + abs("../flight.csv") + ")");
}

TEST_F(InputMessages, InertiaBoxOutsideTheTriangleNamesItsKeyAndLine) {
  // The paper vehicle's Jxx = Jyy = 0.0119: Jxx + Jyy = 0.0238 < Jzz on all of [0.03, 0.05].
  expect_refused(run("certify", certify_case("{Jzz: [0.03, 0.05]}")),
                 "19:15: key 'certify.parameters': expected a box holding a physical vehicle (one point with "
                 "Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx and Jzz + Jxx >= Jyy), found Jxx = 0.0119, Jyy = 0.0119, "
                 "Jzz in [0.03, 0.05], where every point breaks one");
  expect_refused(run("bound",
                     "vehicle: paper\n"
                     "bound:\n"
                     "  horizon: 1.0\n"
                     "  parameters:\n"
                     "    Jxx: [0.05, 0.06]\n"),
                 "5:5: key 'bound.parameters': expected a box holding a physical vehicle (one point with "
                 "Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx and Jzz + Jxx >= Jyy), found Jxx in [0.05, 0.06], Jyy = 0.0119, "
                 "Jzz = 0.0223, where every point breaks one");
}

}  // namespace
}  // namespace qcd::app
