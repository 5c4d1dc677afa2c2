// `qcd certify` (issue 8): bad input exits 2 with one clear message and no
// output; a small case writes certificate.json in the SPEC §10 shape, whose
// witnesses violate when re-evaluated, and a report whose HTML is balanced
// and whose images exist (a headless Chromium screenshot when installed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/certify_case.hpp"
#include "core/params.hpp"
#include "verify/certify.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;

using qcd::testing::CommandRun;
const auto& run = qcd::testing::run_shell;

fs::path scratch(const std::string& name) {
  const auto dir = fs::path(QCD_BINARY_DIR) / "test_scratch" / ("certify_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A small case: attitude channels only, Jxx ±20 % and s_en ∈ [0.5, 1].
std::string small_case(const std::string& parameters, const std::string& gains_extra = "",
                       const std::string& channels = "[phi, theta, psi]") {
  return std::string(R"(name: small
vehicle: paper
duration: 2.0
dt_ctrl: 0.001
controller:
  type: pfoid_smc_bs
  nominal_vehicle: paper
  gains:
    x: {kp: 5.5, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20}
    y: {kp: 6, ki: 0.86, kd: 0.66, kf: 0.66, lambda: 2, k: 20}
    z: {kp: 10, ki: 1.05, kd: 0.11, kf: 0.11, lambda: 2, k: 20}
    phi: {kp: 9, ki: 1.24, kd: 0.33, kf: 0.33, lambda: 1, k: 19}
    theta: {kp: 9, ki: 1.36, kd: 0.33, kf: 0.33, lambda: 1, k: 19}
)") + gains_extra + R"(
trajectory: {type: step, from: [0, 0, 0], to: [1, 1, 1]}
disturbances: {aero_amplitude: 1.0, sensor_amplitude: 1.0, external_scale: 1, seed: 1}
bound:
  horizon: 15.0
  disturbances: {s_en: 1.0, A_ae: 1.0, A_sn: 1.0}
  inputs: {u_phi: [-2, 2], u_theta: [-2, 2], u_psi: [-0.2, 0.2]}
  options: {ipopt: {starts: 2}}
certify:
  channels: )" + channels + R"(
  parameters: )" + parameters + R"(
  width_limit: 0.25
  margin: {tolerance: 0.02, max: 0.5}
  falsification: {points: 1, seed: 1}
)";
}

const std::string kPsiGains = "    psi: {kp: 8, ki: 0.88, kd: 0.13, kf: 0.13, lambda: 3, k: 20}\n";

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(CertifyCli, BadInputExitsTwoWithAClearMessage) {
  const fs::path dir = scratch("bad");
  struct Bad {
    std::string name, text, expect;
  } cases[] = {
      {"lower_gt_upper", small_case("{Jxx: [0.02, 0.01]}", kPsiGains), "lower <= upper"},
      {"unknown_parameter", small_case("{mass: [1.0, 1.2]}", kPsiGains), "'mass'"},
      {"missing_gains", small_case("{Jxx: {relative: 0.1}}"), "none for 'psi'"},
  };
  for (const Bad& b : cases) {
    const fs::path file = dir / (b.name + ".yaml"), out = dir / b.name;
    write(file, b.text);
    const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << b.name << ": " << r.output;
    EXPECT_NE(r.output.find(b.expect), std::string::npos) << b.name << ": " << r.output;
    EXPECT_NE(r.output.find(file.string()), std::string::npos) << b.name << ": names the file: " << r.output;
    EXPECT_FALSE(fs::exists(out / "certificate.json")) << b.name;
  }
}

/// Balanced tags (void elements aside) and the referenced images.
void expect_html_renders(const fs::path& dir) {
  const std::string html = read(dir / "index.html");
  ASSERT_FALSE(html.empty());
  static const std::set<std::string> kVoid = {"meta", "img", "br", "hr", "link", "input", "col", "!doctype"};
  std::vector<std::string> stack;
  const std::regex tag(R"(<(/?)([A-Za-z!][A-Za-z0-9]*)[^>]*?(/?)>)");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), tag); it != std::sregex_iterator(); ++it) {
    std::string name = (*it)[2];
    for (auto& ch : name) ch = char(std::tolower(ch));
    if (kVoid.count(name) || (*it)[3] == "/") continue;
    if ((*it)[1] == "/") {
      ASSERT_FALSE(stack.empty()) << "closing </" << name << "> without an opening tag";
      ASSERT_EQ(stack.back(), name) << "mismatched tags";
      stack.pop_back();
    } else {
      stack.push_back(name);
    }
  }
  EXPECT_TRUE(stack.empty()) << "unclosed <" << (stack.empty() ? "" : stack.back()) << ">";
  const std::regex img(R"re(<img[^>]*src="([^"]+)")re");
  int images = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it, ++images)
    EXPECT_TRUE(fs::exists(dir / std::string((*it)[1]))) << (*it)[1];
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    EXPECT_GT(images, 0);
  }
}

// SPEC §8: a certificate whose envelope X × U a simulated run leaves is
// never plain `holds`. The small case's boxes hold but its runs leave U at
// once (see below); here only ψ is certified, U is |u_ψ| <= 0.2 N·m (the
// runs keep |u_ψ| < 0.06), and X is narrowed to |φ̇| <= 0.01 rad/s, which
// the step of trajectory 1 leaves at once. d⁺_ψ does not depend on φ̇, so
// the boxes still hold.
TEST(CertifyCli, HoldsWithTheEnvelopeLeftSaysSo) {
  const fs::path dir = scratch("envelope_left"), file = dir / "left.yaml", out = dir / "out";
  std::string text = small_case("{Jxx: {relative: 0.2}, s_en: [0.5, 1.0]}", kPsiGains);
  const std::string inputs = "  inputs: {u_phi: [-2, 2], u_theta: [-2, 2], u_psi: [-0.2, 0.2]}";
  const std::string channels = "  channels: [phi, theta, psi]";
  ASSERT_NE(text.find(inputs), std::string::npos);
  ASSERT_NE(text.find(channels), std::string::npos);
  text.replace(text.find(inputs), inputs.size(), "  states: {phi_dot: [-0.01, 0.01]}\n  inputs: {u_psi: [-0.2, 0.2]}");
  text.replace(text.find(channels), channels.size(), "  channels: [psi]");
  write(file, text);
  const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(out / "certificate.json"));
  EXPECT_EQ(j["verdict"], "holds, envelope violated");
  EXPECT_GT(j["envelope"]["runs_leaving"].get<int>(), 0);
  EXPECT_EQ(j["envelope"]["first_exit"]["state"], "phi_dot");
  for (const auto& f : j["falsification"]["runs"]) EXPECT_TRUE(f["left_envelope"].get<bool>());
  EXPECT_TRUE(j["falsification"]["requirements"]["envelope"]["counterexample"].get<bool>());
  for (const auto& b : j["boxes"]) EXPECT_EQ(b["label"], "holds");  // the proof itself stands
  EXPECT_NE(read(out / "report.md").find("Verdict: holds, envelope violated"), std::string::npos);
  EXPECT_NE(r.output.find("verdict: holds, envelope violated"), std::string::npos) << r.output;
}

TEST(CertifyCli, SmallCaseWritesTheCertificateAndARenderableReport) {
  const fs::path dir = scratch("small"), file = dir / "small.yaml", out = dir / "out";
  write(file, small_case("{Jxx: {relative: 0.2}, s_en: [0.5, 1.0]}", kPsiGains));
  // A reproduction beside the output: certify used to rewrite DIR/../index.html then (issue 19).
  fs::create_directories(dir / "reproduction");
  write(dir / "reproduction" / "index.html", "<html></html>");
  const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir / "index.html"));  // nothing written beside --out
  const nlohmann::json j = nlohmann::json::parse(read(out / "certificate.json"));
  // SPEC §10 shape.
  for (const char* key : {"verdict", "channels", "boxes", "margin"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["margin"].contains("all"));
  EXPECT_TRUE(j["margin"].contains("per_parameter"));
  // By hand: β_φ ≥ 0.23/(0.0119·1.2) = 16.1 so kβ ≥ 306, far above d⁺_φ ≤ 10 + 1 + 2·|Δβ| ≈ 20;
  // 1/(β kd) ≤ 0.19 < λ = 1. Seed and energy forms hold on all of P — over
  // U = {|u_φ| <= 2 N·m}, which the flown runs leave at t = 0 (u_φ ≈ 79 N·m
  // there): the certificate says so.
  EXPECT_EQ(j["verdict"], "holds, envelope violated");
  EXPECT_EQ(j["envelope"]["first_exit"]["state"], "u_phi");
  EXPECT_EQ(j["envelope"]["first_exit"]["t"].get<double>(), 0.0);
  for (const auto& b : j["boxes"]) {
    EXPECT_EQ(b["label"], "holds");
    EXPECT_LE(b["lower"]["Jxx"].get<double>(), b["upper"]["Jxx"].get<double>());
  }
  EXPECT_TRUE(j["margin"]["saturated_at_max"].get<bool>());
  EXPECT_FALSE(j["falsification"]["runs"].empty());
  const std::string md = read(out / "report.md");
  EXPECT_EQ(md.find("Verdict: holds"), md.find("Verdict"));  // the verdict sentence comes first
  EXPECT_NE(md.find("qcd certify " + file.string()), std::string::npos);
  expect_html_renders(out);
  // Headless screenshot when a Chromium is installed.
  std::string browser;
  for (const char* b : {"chromium", "chromium-browser", "google-chrome"})
    if (std::system((std::string("command -v ") + b + " >/dev/null 2>&1").c_str()) == 0) browser = b;
  if (browser.empty()) GTEST_SKIP() << "no Chromium installed: screenshot skipped";
  const fs::path shot = dir / "shot.png";
  run(browser + " --headless --disable-gpu --no-sandbox --screenshot=" + shot.string() + " file://" +
      fs::absolute(out / "index.html").string());
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 1000u);
}

TEST(CertifyCli, TooSmallGainIsViolatedWithWitnessesThatViolate) {
  const fs::path dir = scratch("violated"), file = dir / "v.yaml", out = dir / "out";
  // k_ψ = 0.001: kβ ≤ 0.001/(0.0223·0.8) = 0.056 against d⁺_ψ ≥ d_ψ(t = 0) = 5 + 2 = 7.
  write(file, small_case("{Jzz: {relative: 0.2}}",
                         "    psi: {kp: 8, ki: 0.88, kd: 0.13, kf: 0.13, lambda: 3, k: 0.001}\n", "[psi]"));
  const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(out / "certificate.json"));
  EXPECT_EQ(j["verdict"], "violated");
  for (const auto& b : j["boxes"]) {
    ASSERT_TRUE(b.contains("witness"));
    const auto& w = b["witness"];
    EXPECT_EQ(w["inequality"], "k");
    const double jzz = w["point"]["Jzz"].get<double>();
    EXPECT_GE(jzz, b["lower"]["Jzz"].get<double>());
    EXPECT_LE(jzz, b["upper"]["Jzz"].get<double>());
    // Re-evaluated in double: k β(p) = 0.001/Jzz is the left side and it does not exceed |d|.
    EXPECT_NEAR(w["lhs"].get<double>(), 0.001 * (1.0 / jzz), 1e-15);
    EXPECT_GE(w["rhs"].get<double>(), w["lhs"].get<double>());
  }
  EXPECT_EQ(j["margin"]["all"].get<double>(), 0.0);
}

// Seed and energy forms both fail on every box (λ_ψ = 0.001 ≤ 1/(β kd) ≥
// 0.0178/0.13 = 0.14, and k_ψ β ≤ 0.056 against d⁺_ψ ≥ 7): each box lists a
// witness per failing form and inequality — seed λ, seed k, energy k —
// and each, evaluated again here at its own p (and, for k, its t, x, u)
// with the library's β and lumped disturbance d_ψ, is a violation.
TEST(CertifyCli, EveryFailingFormHasItsWitnessAndItViolates) {
  const fs::path dir = scratch("witnesses"), file = dir / "w.yaml", out = dir / "out";
  std::string text = small_case("{Jzz: {relative: 0.2}}",
                                "    psi: {kp: 8, ki: 0.88, kd: 0.13, kf: 0.13, lambda: 0.001, k: 0.001}\n", "[psi]");
  text.replace(text.find("  margin: {tolerance: 0.02, max: 0.5}\n"), 38, "");
  write(file, text);
  const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(out / "certificate.json"));
  const qcd::app::CertifyCase cc = qcd::app::load_certify_case(file.string());
  const qcd::verify::CertifyOptions& o = cc.options;
  ASSERT_TRUE(o.seed_form && o.energy_form);
  const double lambda = 0.001, k = 0.001, kd = 0.13;
  ASSERT_FALSE(j["boxes"].empty());
  for (const auto& b : j["boxes"]) {
    ASSERT_EQ(b["label"], "violated");
    ASSERT_TRUE(b.contains("witnesses"));
    EXPECT_EQ(b["witness"], b["witnesses"][0]);  // SPEC §10's `witness`: the first
    std::set<std::string> found;
    for (const auto& w : b["witnesses"]) {
      const std::string form = w["form"], inequality = w["inequality"];
      found.insert(form + " " + inequality);
      EXPECT_EQ(w["channel"], "psi");
      qcd::verify::ParamPoint p = o.box.lower;  // the fixed coordinates, then the point's free ones
      for (const auto& [name, value] : w["point"].items()) p[std::size_t(qcd::verify::param_index(name))] = value;
      ASSERT_TRUE(o.box.contains(p));
      const double jzz = p[std::size_t(qcd::verify::kPJzz)];
      EXPECT_GE(jzz, b["lower"]["Jzz"].get<double>());
      EXPECT_LE(jzz, b["upper"]["Jzz"].get<double>());
      const double beta = qcd::verify::channel_beta(qcd::kChPsi, p);
      EXPECT_DOUBLE_EQ(beta, 1.0 / jzz);
      if (inequality == "lambda") {
        EXPECT_EQ(form, "seed");
        EXPECT_LE(lambda, 1.0 / (beta * kd)) << "λ ≤ 1/(β kd) at p";
        continue;
      }
      ASSERT_EQ(inequality, "k");
      // d_ψ's coordinates: (t, x, u) inside the case's envelope, the others as written, all of them.
      qcd::verify::Coordinates<double> z{};
      z.fill(std::nan(""));
      z[qcd::verify::kVarT] = w["t"];
      EXPECT_GE(z[qcd::verify::kVarT], 0.0);
      EXPECT_LE(z[qcd::verify::kVarT], 15.0);
      for (int st = 0; st < qcd::kStateSize; ++st) {
        const std::size_t v = std::size_t(qcd::verify::state_var(st));
        z[v] = w["x"][std::string(qcd::kStateNames[std::size_t(st)])];
        EXPECT_GE(z[v], o.envelope.lower[v]);
        EXPECT_LE(z[v], o.envelope.upper[v]);
      }
      for (int in = 0; in < qcd::kInputSize; ++in) {
        const std::size_t v = std::size_t(qcd::verify::input_var(in));
        z[v] = w["u"][std::string(qcd::kInputNames[std::size_t(in)])];
        EXPECT_GE(z[v], o.envelope.lower[v]);
        EXPECT_LE(z[v], o.envelope.upper[v]);
      }
      for (const auto& [name, value] : w["coordinates"].items()) {
        const auto at = std::find(qcd::verify::kVarNames.begin(), qcd::verify::kVarNames.end(), name);
        ASSERT_NE(at, qcd::verify::kVarNames.end()) << name;
        z[std::size_t(at - qcd::verify::kVarNames.begin())] = value;
      }
      for (int v = 0; v < qcd::verify::kVarCount; ++v)
        ASSERT_FALSE(std::isnan(z[std::size_t(v)])) << qcd::verify::kVarNames[std::size_t(v)] << " missing";
      EXPECT_EQ(z[qcd::verify::kVarJzz], jzz);
      const double d = std::abs(qcd::verify::lumped_value(o.envelope.model, qcd::kChPsi, z));
      EXPECT_GE(d, k * beta) << form << ": |d_ψ| ≥ k β(p) at the witness";
      EXPECT_DOUBLE_EQ(w["lhs"].get<double>(), k * beta);
      EXPECT_DOUBLE_EQ(w["rhs"].get<double>(), d);
    }
    EXPECT_EQ(found, (std::set<std::string>{"seed lambda", "seed k", "energy k"}));
  }
}

// The falsification over P with a motor-lag range T_m ∈ [0, 0.02]: its
// corners are P's corners (Jzz at both ends, ±5 %: both physical vehicles,
// Jzz ≤ Jxx + Jyy) at both ends of T_m, and the certificate's runs name T_m.
TEST(CertifyCli, FalsificationCornersTakeBothEndsOfTheMotorLag) {
  const fs::path dir = scratch("corners"), file = dir / "c.yaml", out = dir / "out";
  std::string text = small_case("{Jzz: {relative: 0.05}}", kPsiGains, "[psi]");
  text.replace(text.find("  margin: {tolerance: 0.02, max: 0.5}\n"), 38, "");
  text.replace(text.find("falsification: {points: 1, seed: 1}"), 36,
               "falsification: {points: 1, seed: 1, space: {T_m: [0, 0.02]}}");
  write(file, text);
  const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(out / "certificate.json"));
  const double jzz = qcd::paper_params().Jzz;
  std::set<std::pair<double, double>> corners;
  for (const auto& run : j["falsification"]["runs"]) {
    ASSERT_TRUE(run["point"].contains("T_m")) << run.dump();
    if (run["source"] == "corner") corners.insert({run["point"]["Jzz"].get<double>(), run["point"]["T_m"].get<double>()});
  }
  const std::set<std::pair<double, double>> expected = {
      {0.95 * jzz, 0.0}, {0.95 * jzz, 0.02}, {1.05 * jzz, 0.0}, {1.05 * jzz, 0.02}};
  ASSERT_LE(1.05 * jzz, qcd::paper_params().Jxx + qcd::paper_params().Jyy);
  ASSERT_EQ(corners.size(), expected.size());
  for (auto a = corners.begin(), b = expected.begin(); a != corners.end(); ++a, ++b) {
    EXPECT_NEAR(a->first, b->first, 1e-15);
    EXPECT_EQ(a->second, b->second);
  }
}

/// The file without its one line holding `"wall_seconds":` (the only field
/// allowed to differ between runs); fails when that line is missing or repeated.
std::string without_wall_seconds(const std::string& text) {
  std::istringstream in(text);
  std::string out, line;
  int found = 0;
  while (std::getline(in, line)) {
    if (line.find("\"wall_seconds\":") != std::string::npos) {
      ++found;
      continue;
    }
    out += line + "\n";
  }
  EXPECT_EQ(found, 1) << "certificate.json must hold exactly one wall_seconds field";
  return out;
}

// Determinism (issue 8): the paving stops at its width limit and box budgets,
// never at a wall-clock limit, so two runs of the same case write the same
// certificate.json byte for byte apart from the wall_seconds line — here the
// first with one paving and one falsification thread, the second with two
// (a box's channels are checked side by side, the runs land at their own
// index). The case has a boundary inside P (k_x = 20 against d⁺_x,
// which crosses 20 inside s_en ∈ [0.1, 1]), so the paving refines and has
// holds and violated leaves.
TEST(CertifyCli, TwoRunsWriteIdenticalCertificates) {
  const fs::path dir = scratch("determinism"), file = dir / "d.yaml";
  std::string text = small_case("{m: {relative: 0.2}, s_en: [0.1, 1.0], A_sn: [0.0, 1.0]}", kPsiGains, "[z, x]");
  text.replace(text.find("width_limit: 0.25"), 17, "width_limit: 0.125");
  const std::size_t fals = text.find("falsification: {points: 1, seed: 1}");
  std::string certificates[2];
  for (int k = 0; k < 2; ++k) {
    std::string t = text;
    t.replace(fals, 36, "falsification: {points: 3, seed: 1, threads: " + std::to_string(k + 1) + "}\n  threads: " +
                            std::to_string(k + 1));
    write(file, t);
    const fs::path out = dir / ("out" + std::to_string(k));
    const CommandRun r = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    certificates[k] = read(out / "certificate.json");
  }
  const nlohmann::json j = nlohmann::json::parse(certificates[0]);
  EXPECT_FALSE(j["partial"].get<bool>());
  EXPECT_EQ(j["stats"]["stopped_by"], "ok");
  EXPECT_GT(j["boxes"].size(), 8u);  // refined beyond the first split
  EXPECT_GT(j["volume_by_form"]["energy"]["holds"].get<double>(), 0.0);
  EXPECT_GT(j["volume_by_form"]["energy"]["violated"].get<double>(), 0.0);
  EXPECT_GE(j["falsification"]["runs"].size(), 1u + 8u + 3u);  // the centre, 2³ corners, 3 Sobol points, witnesses
  EXPECT_EQ(without_wall_seconds(certificates[0]), without_wall_seconds(certificates[1]));
  // The volume fractions as written add to 1 exactly (holds + violated
  // first), and each is the leaves' share of P computed here from their
  // sides: the product over P's free dimensions of width / P's width.
  const auto& root_lower = j["inputs"]["box_lower"];
  const auto& root_upper = j["inputs"]["box_upper"];
  std::map<std::string, double> share;
  for (const auto& b : j["boxes"]) {
    double v = 1.0;
    for (const auto& [name, lo] : root_lower.items())
      v *= (b["upper"][name].get<double>() - b["lower"][name].get<double>()) /
           (root_upper[name].get<double>() - lo.get<double>());
    share["selected " + b["label"].get<std::string>()] += v;
    share["seed " + b["seed"].get<std::string>()] += v;
    share["energy " + b["energy"].get<std::string>()] += v;
  }
  for (const auto& [name, volumes] : {std::pair{std::string("selected"), j["volume"]},
                                      std::pair{std::string("seed"), j["volume_by_form"]["seed"]},
                                      std::pair{std::string("energy"), j["volume_by_form"]["energy"]}}) {
    const double h = volumes["holds"], v = volumes["violated"], u = volumes["undecided"];
    EXPECT_EQ((h + v) + u, 1.0) << name;
    EXPECT_NEAR(h, share[name + " holds"], 1e-12) << name;
    EXPECT_NEAR(v, share[name + " violated"], 1e-12) << name;
    EXPECT_NEAR(u, share[name + " undecided"], 1e-12) << name;
  }
  EXPECT_EQ(certificates[0].find("1.0000000000000002"), std::string::npos);
}

// Under `mpirun -np 2` (the paving's channels and the falsification's runs
// shared between the ranks) and `-np 3` (one rank more than the case has
// channels: it owns none) certificate.json is the one-process file apart
// from its wall clock.
TEST(CertifyCli, TwoMpiRanksWriteTheCertificateOfOneProcess) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const fs::path dir = scratch("mpi"), file = dir / "d.yaml";
  std::string text = small_case("{m: {relative: 0.2}, s_en: [0.1, 1.0], A_sn: [0.0, 1.0]}", kPsiGains, "[z, x]");
  text.replace(text.find("width_limit: 0.25"), 17, "width_limit: 0.125");
  text.replace(text.find("falsification: {points: 1, seed: 1}"), 36, "falsification: {points: 5, seed: 1}");
  write(file, text);
  const CommandRun one = run(std::string(QCD_EXE) + " certify " + file.string() + " --out " + (dir / "one").string());
  ASSERT_EQ(one.status, 0) << one.output;
  const CommandRun two = run(qcd::testing::mpirun(2) + QCD_EXE + " certify " + file.string() + " --out " + (dir / "two").string());
  ASSERT_EQ(two.status, 0) << two.output;
  const CommandRun three =
      run(qcd::testing::mpirun(3) + QCD_EXE + " certify " + file.string() + " --out " + (dir / "three").string());
  ASSERT_EQ(three.status, 0) << three.output;
  const std::string a = read(dir / "one" / "certificate.json"), b = read(dir / "two" / "certificate.json");
  const nlohmann::json j = nlohmann::json::parse(a);
  EXPECT_GT(j["falsification"]["runs"].size(), 8u);
  EXPECT_GT(j["boxes"].size(), 8u);  // refined: the ranks exchanged several levels
  EXPECT_EQ(without_wall_seconds(a), without_wall_seconds(b));
  EXPECT_EQ(without_wall_seconds(a), without_wall_seconds(read(dir / "three" / "certificate.json")));
#endif
}

// SIGTERM to rank 1 alone during a paving that would run for hours (width
// limit 1e-9, no box budget): rank 1 stops checking boxes, rank 0 learns it
// at the end of rank 1's chunk and the level ends on both; the certificate
// is written with the boxes decided so far, marked partial and interrupted,
// exit 0, within seconds.
TEST(CertifyCli, SigtermOnOneRankEndsThePavingWithWhatItHasMarkedPartial) {
  QCD_SKIP_WITHOUT_MPI();
#ifdef QCD_MPIEXEC
  const fs::path dir = scratch("mpi_sigterm"), file = dir / "c.yaml";
  std::string text = read(fs::path(QCD_SOURCE_DIR) / "cases/certify/paper_mass20.yaml");
  text.replace(text.find("width_limit: 0.03125"), 20, "width_limit: 1.0e-9");
  text.replace(text.find("  max_boxes: 20000\n  time_limit: 600"), 35, "  max_boxes: 100000000\n  time_limit: 600");
  write(file, text);
  const std::string out = (dir / "out").string();
  const std::string script =
      qcd::testing::mpirun(2) + QCD_EXE + " certify " + file.string() + " --out " + out + " > " + (dir / "log").string() +
      " 2>&1 & P=$!; R=; for i in $(seq 200); do sleep 0.02; "
      "for p in $(pgrep -f '" + out + "'); do tr '\\0' '\\n' < /proc/$p/environ 2>/dev/null | "
      "grep -qx OMPI_COMM_WORLD_RANK=1 && R=$p; done; [ -n \"$R\" ] && break; done; sleep 2; "
      "kill -TERM $R; wait $P; echo status=$?";
  const CommandRun r = run(script);
  ASSERT_NE(r.output.find("status=0"), std::string::npos) << r.output << read(dir / "log");
  const nlohmann::json j = nlohmann::json::parse(read(dir / "out" / "certificate.json"));
  EXPECT_TRUE(j["partial"].get<bool>());
  EXPECT_EQ(j["stats"]["stopped_by"].get<std::string>().rfind("interrupted", 0), 0u) << j["stats"].dump(2);
  EXPECT_GT(j["stats"]["boxes_examined"].get<long>(), 100);  // two seconds of paving were kept
  for (const char* form : {"seed", "energy"}) {
    const auto& v = j["volume_by_form"][form];
    EXPECT_NEAR(v["holds"].get<double>() + v["violated"].get<double>() + v["undecided"].get<double>(), 1.0, 1e-9) << form;
  }
#endif
}

// The demo certification (scripts/demo) ends by its width limit, well inside
// its box budget and time_limit; the seed's λ_z = 2 ≤ 1/kd_z = 1/0.11 fails on
// all of P (β_z = 1), so the seed form is violated everywhere; the energy form
// has its witnesses violate when re-evaluated and its holds boxes hold at
// sampled points of (t, x, u, p).
TEST(CertifyDemo, PavingEndsAtTheWidthLimitWithCheckedLabels) {
  using namespace qcd;
  using namespace qcd::verify;
  const qcd::app::CertifyCase cc =
      qcd::app::load_certify_case(std::string(QCD_SOURCE_DIR) + "/cases/certify/paper_mass20.yaml");
  const CertifyOptions& o = cc.options;
  const Certificate c = certify(o);
  ASSERT_EQ(c.message, "ok");
  EXPECT_FALSE(c.partial);
  EXPECT_LT(c.boxes_examined, o.max_boxes / 2);
  EXPECT_EQ(c.form_verdict[kFormSeed], Label::violated);
  EXPECT_DOUBLE_EQ(c.volume[0][1], 1.0);
  EXPECT_EQ(c.verdict, Label::violated);
  // Every leaf is at most the width limit wide or resolved.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int witnesses = 0, samples = 0;
  for (const CertBox& b : c.boxes) {
    bool lambda_z = false;
    for (const Witness& w : b.witnesses) {
      if (w.inequality == "lambda") {
        lambda_z = lambda_z || (w.channel == kChZ && w.lhs == 2.0 && std::abs(w.rhs - 1.0 / 0.11) < 1e-12);
      } else if (w.inequality == "k") {
        ++witnesses;
        ASSERT_TRUE(b.box.contains(w.point));
        const double d = std::abs(lumped_value(o.envelope.model, w.channel, w.coordinates));
        EXPECT_GE(d, o.gains[w.channel].k * channel_beta(w.channel, w.point));
        EXPECT_EQ(w.lhs, o.gains[w.channel].k * channel_beta(w.channel, w.point));
      }
    }
    EXPECT_TRUE(lambda_z);
    EXPECT_TRUE(b.form_wholly_violated[kFormSeed]);
    if (b.form_label[kFormEnergy] != Label::holds) continue;
    for (int n = 0; n < 20; ++n, ++samples) {
      Coordinates<double> z;
      for (int v = 0; v < kVarCount; ++v)
        z[v] = o.envelope.lower[v] + u(rng) * (o.envelope.upper[v] - o.envelope.lower[v]);
      z[kVarM] = b.box.lower[kPM] + u(rng) * (b.box.upper[kPM] - b.box.lower[kPM]);
      z[kVarSEn] = b.box.lower[kPSEn] + u(rng) * (b.box.upper[kPSEn] - b.box.lower[kPSEn]);
      z[kVarNoise] = u(rng) * b.box.upper[kPASn];
      for (Channel ch : o.channels) {
        ASSERT_LT(std::abs(lumped_value(o.envelope.model, ch, z)), o.gains[ch].k * channel_beta(ch, b.box.lower));
      }
    }
  }
  EXPECT_GT(witnesses, 0);
  EXPECT_GT(samples, 1000);
  // Energy form: a boundary inside P, resolved to the width limit (the
  // boundary layer is at most a few width-limit slabs: 3 dimensions × 1/32).
  EXPECT_GT(c.volume[1][0], 0.5);
  EXPECT_GT(c.volume[1][1], 0.1);
  EXPECT_LT(c.volume_unresolved, 3.0 * o.width_limit);
}

}  // namespace
