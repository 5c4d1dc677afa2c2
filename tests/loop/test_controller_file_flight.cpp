// SPEC §14: the controller file `qcd design` writes (DIR/gains.yaml) flies,
// in any case that names it (`controller: out/gains.yaml`), exactly as the
// design flew it: `qcd simulate` of the design case's trajectory and of the
// 50 s helix with the file gives, bit for bit, the designed flights that
// design.json records (computed inside `qcd design`, from the loop's own
// configuration read back). The design case itself is the simulate case,
// its controller section replaced by the file. `qcd export` of that case
// replays the same flight in its test vectors, and `qcd falsify` at its
// nominal point scores it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/csv.hpp"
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

  // `qcd export` of the same case: its test vectors' first run is that flight, step for step — the
  // controller's inputs (the 12 states) and the library's commands are trajectory.csv's, bit for bit.
  r = run_qcd("export " + dir + "/t1.yaml --target c --out " + dir + "/export");
  ASSERT_EQ(r.status, 0) << r.output;
  const qcd::app::CsvTable traj = qcd::app::read_csv(dir + "/t1/trajectory.csv", {"t"});
  std::ifstream vectors(dir + "/export/qcd_vectors.txt");
  std::string line;
  std::getline(vectors, line);  // the comment
  std::getline(vectors, line);
  ASSERT_EQ(line, "reset");
  std::size_t row = 0;
  const std::array<std::string, 4> commands = {"u_z_cmd", "u_phi_cmd", "u_theta_cmd", "u_psi_cmd"};
  for (; std::getline(vectors, line) && line != "reset"; ++row) {
    std::istringstream in(line.substr(5));
    std::vector<double> v;
    for (double x; in >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), 30u) << line;
    ASSERT_LT(row, traj.rows.size());
    for (int i = 0; i < 12; ++i)
      ASSERT_EQ(v[std::size_t(i)], traj.rows[row][std::size_t(1 + i)]) << "step " << row << ", state " << i;
    for (int i = 0; i < 4; ++i)
      ASSERT_EQ(v[std::size_t(25 + i)], traj.rows[row][traj.column_index(commands[std::size_t(i)])])
          << "step " << row << ", " << commands[std::size_t(i)];
  }
  EXPECT_EQ(row, traj.rows.size());

  // `qcd falsify` of the same case at its one nominal point (a zero-width s_en range: one simulation)
  // flies that flight too: settle_z's robustness equals the one computed here from simulate's
  // trajectory.csv (SPEC §11: max over t ≤ 3 s of min over s ≥ t of 0.1·|step| − |z(s) − z_ref(end)|).
  std::ofstream(dir + "/f1.yaml") << t1 + "falsification:\n  space:\n    s_en: [0.05, 0.05]\n  screen: 4\n"
                                          "  starts: 1\n  iterations: 1\n  budget: {simulations: 8, seconds: 60}\n"
                                          "  seed: 1\n  threads: 1\n";
  r = run_qcd("falsify " + dir + "/f1.yaml --out " + dir + "/f1");
  ASSERT_EQ(r.status, 0) << r.output;
  const json falsification = json::parse(slurp(dir + "/f1/falsification.json"));
  const std::size_t it = traj.column_index("t"), iz = traj.column_index("z"), izr = traj.column_index("z_ref");
  const double final_ref = traj.rows.back()[izr];
  double suffix_min = std::numeric_limits<double>::infinity(), settle = -std::numeric_limits<double>::infinity();
  for (std::size_t k = traj.rows.size(); k-- > 0;) {
    suffix_min = std::min(suffix_min, 0.1 * 1.0 - std::abs(traj.rows[k][iz] - final_ref));
    if (traj.rows[k][it] <= 3.0) settle = std::max(settle, suffix_min);
  }
  EXPECT_EQ(falsification["requirements"]["settle_z"]["worst_robustness"].get<double>(), settle);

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
