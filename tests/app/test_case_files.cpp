// Case files and the `qcd simulate` command (issue 2): good cases run and
// write SPEC §10 files; malformed ones exit 2 with a message naming the problem.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/case_file.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

using qcd::testing::CommandRun;
using qcd::testing::run_qcd;

std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::path(QCD_BINARY_DIR) / "test_scratch" / name;
  std::filesystem::remove_all(dir);
  return dir.string();
}

struct BadCase {
  const char* file;
  const char* expected;         // a piece of the one-line message
  const char* names = nullptr;  // the file the message must name, when not the case itself
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.file; }

class BadCaseFile : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadCaseFile, ExitsTwoNamingTheProblem) {
  const BadCase c = GetParam();
  const std::string path = std::string(QCD_SOURCE_DIR) + "/tests/app/bad_cases/" + c.file;
  const std::string out = scratch(std::string("bad_") + c.file);
  const CommandRun r = run_qcd("simulate " + path + " --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(c.expected), std::string::npos) << "message was: " << r.output;
  const std::string named = c.names ? c.names : c.file;
  EXPECT_NE(r.output.find(named), std::string::npos) << "the message must name " << named << ": " << r.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/trajectory.csv")) << "no partial output on bad input";
  EXPECT_FALSE(std::filesystem::exists(out + "/summary.json"));
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, BadCaseFile,
    ::testing::Values(BadCase{"empty.yaml", "empty case file"}, BadCase{"not_yaml.yaml", "not valid YAML"},
                      BadCase{"top_level_list.yaml", "expected a YAML mapping"},
                      BadCase{"missing_duration.yaml", "missing required key 'duration'"},
                      BadCase{"wrong_type.yaml", "key 'duration': expected a number, found 'ten'"},
                      BadCase{"negative_mass.yaml", "key 'vehicle.m': expected a positive number, found '-1.0'"},
                      BadCase{"nan_duration.yaml", "expected a finite number"},
                      BadCase{"unknown_key.yaml", "unknown key 'durration'"},
                      BadCase{"inertia_triangle.yaml", "Jxx + Jyy >= Jzz"},
                      BadCase{"unknown_vehicle.yaml", "found 'boeing747'"},
                      BadCase{"short_input.yaml", "expected a list of 4 numbers"},
                      BadCase{"zero_substeps.yaml", "key 'substeps': expected an integer from 1 to 1000"},
                      BadCase{"missing_csv.yaml", "key 'inputs.csv': expected an existing CSV file (relative to the case), found 'no_such_file.csv' (no such file: ", "no_such_file.csv"},
                      BadCase{"csv_with_nan.yaml", "bad_inputs.csv:3: column 'u_z': expected a finite number", "bad_inputs.csv"},
                      BadCase{"csv_missing_column.yaml", "missing column 'u_psi'", "missing_column.csv"},
                      BadCase{"fractional_periods.yaml", "whole number of control periods"},
                      BadCase{"tilt_beyond.yaml", "below pi/2"},
                      BadCase{"bad_actuator.yaml", "one of ideal, quadratic, command"},
                      // issue 19: beyond what even a streamed run takes (the in-memory
                      // commands' limit is tested in test_streaming.cpp)
                      BadCase{"too_long.yaml", "key 'duration': duration / dt_ctrl exceeds 1e8 control periods"},
                      // SPEC §2's two lags (issue 15)
                      BadCase{"speed_lag_on_command.yaml", "key 'vehicle.actuator.speed_lag': no speed lag on a 'command' actuator"},
                      BadCase{"both_lags_on_ideal.yaml", "key 'vehicle.actuator.speed_lag': only one of 'motor_lag' and 'speed_lag'"},
                      BadCase{"negative_motor_lag.yaml", "key 'vehicle.actuator.motor_lag': expected a number >= 0, found '-0.01'"},
                      BadCase{"old_time_constant.yaml", "key 'vehicle.actuator.time_constant': expected 'motor_lag'"},
                      // SPEC §10's divergence limits
                      BadCase{"zero_position_limit.yaml", "key 'limits.position_error': expected a positive number, found '0'"},
                      BadCase{"negative_speed_limit.yaml", "key 'limits.speed': expected a positive number, found '-5'"}),
    [](const auto& info) {
      std::string n = info.param.file;
      return n.substr(0, n.find('.'));
    });

TEST(CaseFiles, ErrorsCarryLineAndColumn) {
  try {
    parse_case("vehicle: paper\nduration: 1\ninputs:\n  constant: [1, 2, x, 4]\n", "inline.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("inline.yaml:4:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inputs.constant[2]"), std::string::npos) << e.what();
  }
}

TEST(CaseFiles, VehicleOverridesKeepThePreset) {
  const Case c = parse_case("vehicle: {preset: paper, m: 1.344}\nduration: 1\ninputs: {constant: [0, 0, 0, 0]}\n",
                            "inline.yaml");
  EXPECT_DOUBLE_EQ(c.vehicle.m, 1.344);
  EXPECT_DOUBLE_EQ(c.vehicle.Jxx, 0.0119);
  EXPECT_EQ(c.sim.steps(), 1000);
}

TEST(SimulateCommand, HoverCaseWritesSpecFiles) {
  const std::string out = scratch("hover");
  const CommandRun r = run_qcd("simulate " + std::string(QCD_SOURCE_DIR) + "/cases/open_loop/hover.yaml --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const CsvTable t = read_csv(out + "/trajectory.csv");
  const std::vector<std::string> expected = {"t", "phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot",
                                             "z", "z_dot", "x", "x_dot", "y", "y_dot", "u_z", "u_phi",
                                             "u_theta", "u_psi", "omega_1", "omega_2", "omega_3", "omega_4"};
  EXPECT_EQ(t.columns, expected);
  ASSERT_EQ(t.rows.size(), 10001u);
  EXPECT_DOUBLE_EQ(t.rows.back()[0], 10.0);
  for (const auto& row : t.rows) ASSERT_NEAR(row[t.column_index("z")], 0.0, 1e-12);
  // Hover rotor speed: Ω = sqrt(m g / (4 kf)).
  EXPECT_NEAR(t.rows[5][t.column_index("omega_1")], std::sqrt(1.12 * 9.8 / (4 * 7.73213e-6)), 1e-9);
  std::ifstream js(out + "/summary.json");
  std::stringstream ss;
  ss << js.rdbuf();
  EXPECT_NE(ss.str().find("\"status\": \"ok\""), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("\"diverged_at\": null"), std::string::npos);
}

TEST(SimulateCommand, CsvInputsAreHeldBetweenRows) {
  const std::string out = scratch("roll_step");
  const CommandRun r = run_qcd("simulate " + std::string(QCD_SOURCE_DIR) + "/cases/open_loop/roll_step.yaml --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const CsvTable t = read_csv(out + "/trajectory.csv");
  // The roll rate integrates the held torque: after equal +0.02 and −0.02
  // halves it returns to zero once the 12.5 ms rotor lag has died out (0.8 s);
  // only the small gyroscopic coupling remains.
  const auto phi_dot = t.column("phi_dot");
  EXPECT_GT(phi_dot[400], 0.0);
  EXPECT_NEAR(phi_dot[800], 0.0, 0.02 * phi_dot[400]);
}

TEST(SimulateCommand, FlagsOutOfRangeGiveExitTwo) {
  EXPECT_EQ(run_qcd("simulate").status, 2);
  EXPECT_EQ(run_qcd("simulate /no/such/case.yaml --out /tmp/x").status, 2);
  EXPECT_EQ(run_qcd("no_such_command").status, 2);
  EXPECT_EQ(run_qcd("--help").status, 0);
  const CommandRun v = run_qcd("version");
  EXPECT_EQ(v.status, 0);
  EXPECT_NE(v.output.find("qcd 0.1.0"), std::string::npos) << v.output;
}

}  // namespace
}  // namespace qcd::app
