// SPEC §14: the controller file `qcd design` writes (DIR/gains.yaml) flies,
// in any case that names it (`controller: out/gains.yaml`), exactly as the
// design flew it: `qcd simulate` of the design case's trajectory and of the
// 50 s helix with the file gives, bit for bit, the designed flights that
// design.json records (computed inside `qcd design`, from the loop's own
// configuration read back). The design case itself is the simulate case,
// its controller section replaced by the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

using nlohmann::json;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const std::string kSmall = std::string(QCD_SOURCE_DIR) + "/tests/loop/cases/design_small.yaml";

/// The design case with its controller section replaced by `controller: out/gains.yaml`.
std::string flying_the_file(std::string text) {
  const std::size_t from = text.find("controller:\n"), to = text.find("trajectory:");
  EXPECT_NE(from, std::string::npos);
  return text.substr(0, from) + "controller: out/gains.yaml\n" + text.substr(to);
}

void expect_same_flight(const json& simulated, const json& designed, const std::string& what) {
  ASSERT_TRUE(designed.is_object()) << what << ": design.json has no such flight";
  EXPECT_EQ(simulated["status"], designed["status"]) << what;
  ASSERT_TRUE(designed["metrics"].is_object()) << what;
  int compared = 0;
  for (const auto& [channel, m] : designed["metrics"].items())
    for (const auto& [metric, v] : m.items()) {
      EXPECT_EQ(simulated["metrics"][channel][metric], v) << what << ": " << channel << "." << metric;
      compared += v.is_number() ? 1 : 0;
    }
  EXPECT_GE(compared, 24) << what << ": too few metrics compared";
}

TEST(ControllerFile, DesignGainsFlyInSimulateAsTheDesignFlewThem) {
  const std::string dir = fresh_dir("controller_file_design");
  const auto d = run_qcd("design " + kSmall + " --out " + dir + "/out");
  ASSERT_EQ(d.status, 0) << d.output;
  const json design = json::parse(slurp(dir + "/out/design.json"));
  ASSERT_EQ(design["gains"], "gains.yaml");
  ASSERT_TRUE(design["flights"].is_object()) << design.dump(1).substr(0, 400);
  // The file's first lines say what it is and how to fly it.
  const std::string file = slurp(dir + "/out/gains.yaml");
  EXPECT_NE(file.find("controller:\n  type: smc_bs\n"), std::string::npos) << file.substr(0, 600);
  EXPECT_NE(file.find("certificate:"), std::string::npos) << "the certified box travels with the law";

  const std::string t1 = flying_the_file(slurp(kSmall));
  std::ofstream(dir + "/t1.yaml") << t1;
  auto r = run_qcd("simulate " + dir + "/t1.yaml --no-plots --out " + dir + "/t1");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_same_flight(json::parse(slurp(dir + "/t1/summary.json")), design["flights"]["trajectory 1"]["designed"],
                     "trajectory 1");

  std::string helix = t1;
  helix.replace(helix.find("duration: 4.0"), 13, "duration: 50.0");
  helix.replace(helix.find("trajectory: {"), helix.find('\n', helix.find("trajectory: {")) - helix.find("trajectory: {"),
                "trajectory: {type: helix, radius: 1.0, omega: 0.5, climb_rate: 0.1, psi: 0}");
  std::ofstream(dir + "/helix.yaml") << helix;
  r = run_qcd("simulate " + dir + "/helix.yaml --no-plots --out " + dir + "/helix");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_same_flight(json::parse(slurp(dir + "/helix/summary.json")), design["flights"]["helix"]["designed"], "helix");
}

}  // namespace
