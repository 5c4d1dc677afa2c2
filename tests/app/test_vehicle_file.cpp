// SPEC §14's vehicle files: a vehicle written by value reads back field for
// field (the named presets of core/params.cpp as the independent reference),
// a case names a vehicle file with `vehicle: path` (relative to the case), and
// the file's `uncertainty:` box is P for certify where the case lists no
// certify.parameters.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "app/case_file.hpp"
#include "app/certify_case.hpp"
#include "app/errors.hpp"
#include "app/vehicle_file.hpp"
#include "app/yaml_reader.hpp"
#include "tests/support/files.hpp"

namespace qcd::app {
namespace {

void expect_same_vehicle(const QuadParams& a, const QuadParams& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source, b.source);
  for (auto [x, y] : {std::pair{a.m, b.m}, {a.g, b.g}, {a.l, b.l}, {a.Jxx, b.Jxx}, {a.Jyy, b.Jyy}, {a.Jzz, b.Jzz},
                      {a.Jr, b.Jr}, {a.kf, b.kf}, {a.km, b.km}, {a.layout.yaw_per_thrust, b.layout.yaw_per_thrust},
                      {a.actuator.motor_lag, b.actuator.motor_lag}, {a.actuator.lag(), b.actuator.lag()},
                      {a.actuator.kf, b.actuator.kf}, {a.actuator.omega_max, b.actuator.omega_max},
                      {a.actuator.c0, b.actuator.c0}, {a.actuator.c1, b.actuator.c1}, {a.actuator.c2, b.actuator.c2}})
    EXPECT_EQ(x, y);
  EXPECT_EQ(a.actuator.kind, b.actuator.kind);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a.layout.rotors[std::size_t(i)].position, b.layout.rotors[std::size_t(i)].position);
    EXPECT_EQ(a.layout.rotors[std::size_t(i)].spin, b.layout.rotors[std::size_t(i)].spin);
  }
}

TEST(VehicleFile, EveryNamedVehicleReadsBackFromItsValues) {
  for (const std::string& name : named_param_sets()) {
    SCOPED_TRACE(name);
    QuadParams p;
    ASSERT_TRUE(named_params(name, &p));
    const YamlReader root = YamlReader::parse("vehicle:\n" + vehicle_mapping_yaml(p, "  "), name + ".yaml");
    expect_same_vehicle(read_vehicle(root, "vehicle"), p);
  }
}

TEST(VehicleFile, ACaseNamesItByPathAndCertifyReadsItsBoxAsP) {
  const std::string dir = testing::fresh_dir("vehicle_file");
  QuadParams p = paper_params();
  p.name = "paper_measured";
  std::ofstream(dir + "/vehicle.yaml") << "vehicle:\n" + vehicle_mapping_yaml(p, "  ") +
                                              "uncertainty:\n  m: [1.0, 1.25]\n  Jxx: [0.0115, 0.0125]\n";
  // The shipped certify case with its vehicle from the file and no parameter box of its own.
  std::string text = testing::slurp(std::string(QCD_SOURCE_DIR) + "/cases/certify/paper_mass20.yaml");
  text.replace(text.find("vehicle: paper\n"), 15, "vehicle: vehicle.yaml\n");
  const std::size_t from = text.find("  parameters:\n"), to = text.find("\n  ", text.find("A_sn: [0.0, 1.0]"));
  ASSERT_NE(from, std::string::npos);
  text.erase(from, to + 1 - from);
  const std::string margin = "margin: {tolerance: 0.05, max: 0.5, parameters: [m]}";
  ASSERT_NE(text.find(margin), std::string::npos);
  text.replace(text.find(margin), margin.size(), "margin: {enabled: false}");
  std::ofstream(dir + "/case.yaml") << text;
  const CertifyCase cc = load_certify_case(dir + "/case.yaml");
  expect_same_vehicle(cc.simulation.vehicle, p);
  const verify::ParamBox& box = cc.options.box;
  EXPECT_EQ(box.lower[std::size_t(verify::kPM)], 1.0);
  EXPECT_EQ(box.upper[std::size_t(verify::kPM)], 1.25);
  EXPECT_EQ(box.lower[std::size_t(verify::kPJxx)], 0.0115);
  EXPECT_EQ(box.upper[std::size_t(verify::kPJxx)], 0.0125);
  EXPECT_EQ(box.lower[std::size_t(verify::kPJyy)], p.Jyy);  // the rest nominal
  EXPECT_EQ(box.upper[std::size_t(verify::kPJyy)], p.Jyy);
  // A vehicle file's box wholly outside the inertia triangle: named by the file's key and line.
  std::ofstream(dir + "/flat.yaml") << "vehicle:\n" + vehicle_mapping_yaml(p, "  ") + "uncertainty:\n  Jzz: [0.03, 0.05]\n";
  std::string flat = text;
  flat.replace(flat.find("vehicle: vehicle.yaml"), 21, "vehicle: flat.yaml\n");
  std::ofstream(dir + "/flat_case.yaml") << flat;
  try {
    (void)load_certify_case(dir + "/flat_case.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    // yaml-cpp marks a block mapping at its first key: the line after `uncertainty:`, column 3.
    const std::string mapping = vehicle_mapping_yaml(p, "  ");
    const int line = 3 + int(std::count(mapping.begin(), mapping.end(), '\n'));
    EXPECT_EQ(m, dir + "/flat.yaml:" + std::to_string(line) + ":3: key 'uncertainty': expected a box holding a physical "
                 "vehicle (one point with Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx and Jzz + Jxx >= Jyy), found Jxx = 0.0119, "
                 "Jyy = 0.0119, Jzz in [0.03, 0.05], where every point breaks one");
  }
  // A missing vehicle file: the case, its line, the key and the path looked for.
  std::string missing = text;
  missing.replace(missing.find("vehicle: vehicle.yaml"), 21, "vehicle: nowhere.yaml");
  std::ofstream(dir + "/missing.yaml") << missing;
  try {
    (void)load_case(dir + "/missing.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(dir + "/missing.yaml:", 0), 0u) << m;
    EXPECT_NE(m.find(": key 'vehicle': expected a named vehicle ("), std::string::npos) << m;
    EXPECT_NE(m.find("found 'nowhere.yaml' (no such file: " + dir + "/nowhere.yaml)"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace qcd::app
