// `qcd bound` (issue 7): bad input exits 2 with one message naming the file
// and key and writes nothing; a good case writes bounds.json in the SPEC §10
// format and a Markdown table.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/bound_case.hpp"
#include "app/errors.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace qcd::app {
namespace {

using qcd::testing::CommandRun;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::path(QCD_BINARY_DIR) / "test_scratch" / ("bound_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A small valid case; `bound_extra` lines are appended inside `bound:`.
std::string case_text(const std::string& bound_extra, const std::string& top_extra = "") {
  return "name: small\nvehicle: paper\n" + top_extra +
         "bound:\n"
         "  horizon: 3.0\n"
         "  channels: [phi, z]\n"
         "  disturbances: {s_en: 0.1, A_ae: 1.0, A_sn: 1.0}\n"
         "  states: {phi: [-0.3, 0.3], theta: [-0.3, 0.3], theta_dot: [-2, 2], psi_dot: [-2, 2]}\n"
         "  inputs: {u_z: [5, 15], u_phi: [-1, 1]}\n"
         "  omega_bar: [-100, 100]\n" +
         bound_extra;
}

struct BadBound {
  const char* name;
  std::string text;
  const char* expected;  // a piece of the message
  const char* key;       // the key the message must name
};

class BadBoundCase : public ::testing::TestWithParam<BadBound> {};

TEST_P(BadBoundCase, ExitsTwoNamingFileAndKey) {
  const BadBound b = GetParam();
  const auto dir = scratch(b.name);
  const auto file = dir / (std::string(b.name) + ".yaml");
  std::ofstream(file) << b.text;
  const auto out = dir / "out";
  const CommandRun r = run_qcd("bound " + file.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(b.expected), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(b.key), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(file.filename().string()), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out / "bounds.json"));
  // The library reports the same as an InputError.
  EXPECT_THROW(parse_bound_case(b.text, b.name), InputError);
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, BadBoundCase,
    ::testing::Values(
        BadBound{"inverted_box", case_text("  parameters: {m: [1.3, 0.9]}\n"), "empty box", "m"},
        BadBound{"inverted_state", case_text("", "").replace(case_text("", "").find("[-2, 2]"), 7, "[2, -2]"),
                 "empty box", "theta_dot"},
        BadBound{"zero_horizon", case_text("").replace(case_text("").find("horizon: 3.0"), 12, "horizon: 0.0"),
                 "horizon T > 0", "horizon"},
        BadBound{"negative_horizon", case_text("").replace(case_text("").find("horizon: 3.0"), 12, "horizon: -1"),
                 "horizon T > 0", "horizon"},
        BadBound{"nan_bound", case_text("  parameters: {Jxx: [.nan, 0.02]}\n"), "finite number", "Jxx"},
        BadBound{"unknown_key", case_text("  paramters: {m: [1, 1.2]}\n"), "paramters", "paramters"},
        BadBound{"nonpositive_mass", case_text("  parameters: {m: [0.0, 1.2]}\n"), "lower > 0", "m"},
        BadBound{"tilt_too_large", case_text("").replace(case_text("").find("phi: [-0.3, 0.3]"), 16,
                                                         "phi: [-1.6, 0.3]"),
                 "pi/2", "phi"},
        BadBound{"unknown_channel", case_text("").replace(case_text("").find("[phi, z]"), 8, "[phi, w]"),
                 "channel names", "channels"},
        BadBound{"kf_in_box", case_text("  parameters: {kf: [7e-6, 8e-6]}\n"), "does not enter", "kf"}),
    [](const ::testing::TestParamInfo<BadBound>& info) { return std::string(info.param.name); });

TEST(BoundCommand, WritesBoundsJsonInTheSpecFormat) {
  const auto dir = scratch("good");
  const auto file = dir / "small.yaml";
  std::ofstream(file) << case_text("  parameters: {m: {relative: 0.2}, Jxx: {relative: 0.2}, l: {relative: 0.05}}\n");
  const CommandRun r = run_qcd("bound " + file.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(dir / "out" / "bounds.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["partial"], false);
  ASSERT_EQ(j["channels"].size(), 2u);
  for (const char* ch : {"phi", "z"}) {
    const auto& c = j["channels"][ch];
    for (const char* key : {"lower", "upper", "gap", "witness", "boxes", "seconds"}) EXPECT_TRUE(c.contains(key)) << key;
    EXPECT_LE(c["lower"].get<double>(), c["upper"].get<double>());
    EXPECT_LE(c["gap"].get<double>(), 1e-3);
    EXPECT_EQ(c["witness"].size(), std::size_t(verify::kVarCount));  // every coordinate by name
    EXPECT_TRUE(c["witness"].contains("theta_dot") && c["witness"].contains("m") &&
                c["witness"].contains("ext_phase") && c["witness"].contains("aero_phase"));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "bounds.md"));
  // The same report as a page (issue 19: bound wrote Markdown only).
  const std::string html = slurp((dir / "out" / "index.html").string());
  EXPECT_NE(html.find("<table"), std::string::npos);
  EXPECT_NE(html.find("Witnesses"), std::string::npos);
}

TEST(BoundCase, PaperBoxIsTheIssueSevenBox) {
  // The benchmark box (bench/bench_verify.cpp, tests/verify/test_bound.cpp):
  // mass ±20 %, inertias ±20 %, arm ±5 %, angles ±35°, rates ±5 rad/s.
  const BoundCase c = load_bound_case(std::string(QCD_SOURCE_DIR) + "/cases/bound/paper_box.yaml");
  const auto& p = c.problem;
  const QuadParams n = paper_params();
  EXPECT_DOUBLE_EQ(p.lower[verify::kVarM], 0.8 * n.m);
  EXPECT_DOUBLE_EQ(p.upper[verify::kVarM], 1.2 * n.m);
  EXPECT_DOUBLE_EQ(p.upper[verify::kVarJzz], 1.2 * n.Jzz);
  EXPECT_DOUBLE_EQ(p.lower[verify::kVarL], 0.95 * n.l);
  EXPECT_DOUBLE_EQ(p.upper[verify::state_var(kTheta)], 35.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(p.lower[verify::state_var(kPsiDot)], -5.0);
  EXPECT_DOUBLE_EQ(p.upper[verify::kVarT], 15.0);
  EXPECT_DOUBLE_EQ(p.upper[verify::kVarNoise], 1.0);
  EXPECT_EQ(p.channels.size(), 6u);
  EXPECT_DOUBLE_EQ(c.options.relative_gap, 1e-3);
}

}  // namespace
}  // namespace qcd::app
