// The certified design loop (issue 17, loop/design_loop.hpp): a small case
// reaches `achieved`, and its gains are re-checked here against d⁺ computed
// independently (a dense grid in t for the periodic terms and the closed-form
// thrust mismatch), at the certificate's boxes and at 10⁴ random points of P;
// a fresh falsification with twice the budget finds nothing; a case beyond
// the tilt limit ends `not achieved` naming it; the outputs are deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "app/design_case.hpp"
#include "tests/support/files.hpp"
#include "tests/support/run_qcd.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using qcd::testing::fresh_dir;
using qcd::testing::run_qcd;
using qcd::testing::slurp;

const std::string kSmall = std::string(QCD_SOURCE_DIR) + "/tests/loop/cases/design_small.yaml";
const double kPi = std::numbers::pi;

/// sup over t ∈ [0, T] of f on a grid of 2·10⁵ steps, plus the grid's
/// worst error (step × a bound of |f'| / 2) so the value is an upper bound.
template <class F>
double grid_sup(F f, double T, double slope) {
  const int n = 200000;
  double best = -1e300;
  for (int i = 0; i <= n; ++i) best = std::max(best, f(T * i / n));
  return best + 0.5 * (T / n) * slope;
}

/// The case's d_i without model mismatch (s_en = 0.05, A_ae = 0.5, no noise, no wind):
/// sup over t of ±(periodic term) (SPEC §3), per sign.
struct PeriodicSups {
  double rot, yaw;          // sup |·| of the roll/pitch and yaw terms
  double z_up, z_down;      // sup of d_z and of −d_z
};

PeriodicSups periodic_sups(double s, double a, double T) {
  PeriodicSups p{};
  const double slope_rot = s * 4 * kPi / 3 + 2 * a, slope_yaw = s * kPi + 2 * a, slope_z = s * 4 * kPi / 6 + 2 * a;
  auto rot = [&](double t) { return s * (7 + 2 * std::cos(2 * kPi * t / 3)) + a * std::sin(2 * t); };
  auto yaw = [&](double t) { return s * (5 + 2 * std::cos(kPi * t / 2)) + a * std::sin(2 * t); };
  auto dz = [&](double t) { return -s * (18 + 4 * std::cos(kPi * t / 6)) + a * std::sin(2 * t); };
  p.rot = std::max(grid_sup(rot, T, slope_rot), grid_sup([&](double t) { return -rot(t); }, T, slope_rot));
  p.yaw = std::max(grid_sup(yaw, T, slope_yaw), grid_sup([&](double t) { return -yaw(t); }, T, slope_yaw));
  p.z_up = grid_sup(dz, T, slope_z);
  p.z_down = grid_sup([&](double t) { return -dz(t); }, T, slope_z);
  return p;
}

/// sup |d_z| at mass m: the thrust mismatch cφcθ·u_z·(1/m − 1/m̂) over
/// u_z ∈ [0, 20] N and cφcθ ∈ [cos²0.3, 1] ranges over [min(0, 20Δ), max(0, 20Δ)].
double dz_sup(const PeriodicSups& p, double m, double m_hat) {
  const double delta = 20.0 * (1.0 / m - 1.0 / m_hat);
  return std::max(p.z_up + std::max(0.0, delta), p.z_down + std::max(0.0, -delta));
}

TEST(DesignLoop, SmallCaseIsAchievedAndItsGainsPassAnIndependentCheck) {
  const qcd::app::DesignCase dc = qcd::app::load_design_case(kSmall);
  const qcd::loop::DesignLoopSummary s = qcd::loop::design_loop(dc.options);
  std::printf("%s", s.brief_report().c_str());
  ASSERT_TRUE(s.is_valid()) << s.message;
  ASSERT_TRUE(s.achieved) << s.binding;
  EXPECT_LE(s.rounds.size(), 3u);
  EXPECT_TRUE(s.final_certified);
  EXPECT_DOUBLE_EQ(s.rounds.back().certified_fraction, 1.0);
  EXPECT_EQ(s.rounds.back().verdict, "holds");
  // Where the envelope grew, d⁺ of the next round is at least the previous
  // (its box contains the previous one).
  for (std::size_t i = 1; i < s.rounds.size(); ++i) {
    if (s.rounds[i - 1].grown.empty()) continue;
    for (int c = 0; c < qcd::kChannelCount; ++c) {
      if (!std::isfinite(s.rounds[i].d_plus_upper[std::size_t(c)])) continue;
      EXPECT_GE(s.rounds[i].d_plus_upper[std::size_t(c)], s.rounds[i - 1].d_plus_lower[std::size_t(c)]);
    }
  }
  // The starting k_z = 2 could not hold: the loop raised it.
  EXPECT_GT(s.final.gains[qcd::kChZ].k, 2.0);

  const qcd::QuadParams nominal = qcd::paper_params();
  const PeriodicSups p = periodic_sups(0.05, 0.5, 4.0);
  const double beta_phi = nominal.l / nominal.Jxx, beta_theta = nominal.l / nominal.Jyy, beta_psi = 1.0 / nominal.Jzz;
  const auto& gn = s.final.gains;
  // Attitude channels: the mass does not enter their d_i or β.
  EXPECT_GT(gn[qcd::kChPhi].k * beta_phi, p.rot);
  EXPECT_GT(gn[qcd::kChTheta].k * beta_theta, p.rot);
  EXPECT_GT(gn[qcd::kChPsi].k * beta_psi, p.yaw);
  for (const qcd::Channel c : {qcd::kChPhi, qcd::kChTheta, qcd::kChPsi, qcd::kChZ}) EXPECT_GT(gn[c].lambda, 0.0);
  // z on every leaf of the certificate: |1/m − 1/m̂| is largest at an end of the box.
  const auto& cert = s.certification.certificate;
  ASSERT_FALSE(cert.boxes.empty());
  const int km = qcd::verify::kPM;
  for (const auto& b : cert.boxes) {
    const double worst = std::max(dz_sup(p, b.box.lower[km], nominal.m), dz_sup(p, b.box.upper[km], nominal.m));
    EXPECT_GT(gn[qcd::kChZ].k, worst) << "box m ∈ [" << b.box.lower[km] << ", " << b.box.upper[km] << "]";
  }
  // z at 10⁴ random masses of P = m̂·[0.9, 1.1].
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> mass(0.9 * nominal.m, 1.1 * nominal.m);
  for (int i = 0; i < 10000; ++i) {
    const double m = mass(rng);
    ASSERT_GT(gn[qcd::kChZ].k, dz_sup(p, m, nominal.m)) << "m = " << m;
  }

  // A fresh falsification with twice the budget (another seed) finds nothing.
  qcd::verify::FalsifyOptions fo = s.certification.falsification_options;
  fo.max_simulations *= 2;
  fo.screen *= 2;
  fo.seed += 1;
  fo.progress = nullptr;
  fo.interrupt = nullptr;
  const qcd::verify::FalsifySummary f = qcd::verify::falsify(fo);
  ASSERT_TRUE(f.is_valid()) << f.message;
  for (const auto& q : f.requirements) EXPECT_FALSE(q.counterexample) << q.name << ": " << q.worst;
}

std::string variant(const std::vector<std::pair<std::string, std::string>>& edits, const std::string& out) {
  return qcd::testing::edited_copy(kSmall, edits, out);
}

TEST(DesignLoop, ACaseBeyondTheTiltLimitIsNotAchievedAndSaysWhy) {
  // x certified with s_en = 0.5: d⁺_x ≥ 0.5·22 = 11, far above a_max =
  // 9·cos²0.3/m̂·tan 35° ≈ 5.1 (u_z ≥ 9 N): no gains can hold.
  const std::string dir = fresh_dir("design_tilt");
  const std::string c = variant({{"disturbances: {s_en: 0.05, A_ae: 0.5}", "disturbances: {s_en: 0.5, A_ae: 0.5}"},
                                 {"  channels: [phi, theta, psi, z]\n  disturbances",
                                  "  channels: [phi, theta, psi, z, x]\n  disturbances"},
                                 {"u_z: [0.0, 20.0]", "u_z: [9.0, 20.0]"},
                                 {"certify:\n  channels: [phi, theta, psi, z]", "certify:\n  channels: [phi, theta, psi, z, x]"}},
                                dir + "/case.yaml");
  const auto r = run_qcd("design " + c + " --out " + dir + "/out");
  ASSERT_EQ(r.status, 0) << r.output;
  const json j = json::parse(slurp(dir + "/out/design.json"));
  EXPECT_EQ(j["status"], "not achieved");
  const std::string binding = j["binding"].get<std::string>();
  EXPECT_NE(binding.find("d⁺_x = "), std::string::npos) << binding;
  EXPECT_NE(binding.find("> a_max = 5.1"), std::string::npos) << binding;
  EXPECT_NE(binding.find("no gains can hold at s_en = 0.5"), std::string::npos) << binding;
  EXPECT_NE(r.output.find("design: not achieved — d⁺_x"), std::string::npos) << r.output;
  EXPECT_NE(slurp(dir + "/out/report.md").find("Verdict: not achieved — d⁺_x"), std::string::npos);
}

// With x certified on a box where the tilt limit leaves room (s_en = 0.05,
// u_z ≥ 9 N), the loop checks tilt feasibility each round; the certificate
// of the round its gains come from records that check (not null), the one
// the round made, with a_max = a_g,min·tan(max tilt) from that round's X × U
// (a_g,min = max(0.1 g, u_z,min·max(cos φ cos θ, 0.3)/m̂), SPEC §8).
TEST(DesignLoop, TheCertificateRecordsTheTiltFeasibilityTheRoundChecked) {
  const std::string dir = fresh_dir("design_tilt_recorded");
  const std::string c = variant({{"  channels: [phi, theta, psi, z]\n  disturbances",
                                  "  channels: [phi, theta, psi, z, x]\n  disturbances"},
                                 {"u_z: [0.0, 20.0]", "u_z: [9.0, 20.0]"},
                                 {"certify:\n  channels: [phi, theta, psi, z]", "certify:\n  channels: [phi, theta, psi, z, x]"},
                                 {"free: {z: [k]}", "free: {z: [k], x: [k]}"},
                                 {"bounds: {z: {k: [0.5, 40]}}", "bounds: {z: {k: [0.5, 40]}, x: {k: [0.5, 5]}}"},
                                 {"max_rounds: 3", "max_rounds: 1"}},
                                dir + "/case.yaml");
  qcd::app::DesignCase dc = qcd::app::load_design_case(c);
  dc.options.log = nullptr;
  const qcd::loop::DesignLoopSummary s = qcd::loop::design_loop(dc.options);
  std::printf("%s", s.brief_report().c_str());
  ASSERT_TRUE(s.is_valid()) << s.message;
  ASSERT_GE(s.final_round, 1) << s.binding;
  const qcd::loop::DesignRound& r = s.rounds[std::size_t(s.final_round - 1)];
  ASSERT_TRUE(r.tilt && r.tilt->is_valid());
  ASSERT_TRUE(s.certification.tilt.has_value());
  EXPECT_EQ(s.certification.tilt->a_max, r.tilt->a_max);
  EXPECT_EQ(s.certification.tilt->x.dplus_upper, r.tilt->x.dplus_upper);
  const qcd::QuadParams nominal = qcd::paper_params();
  const auto largest = [&](int st) { return std::max(std::abs(r.envelope.lower[std::size_t(st)]), std::abs(r.envelope.upper[std::size_t(st)])); };
  const double a_g_min = std::max(0.1 * nominal.g, std::max(r.envelope.input_lower[0], 0.0) *
                                                       std::max(std::cos(largest(qcd::kPhi)) * std::cos(largest(qcd::kTheta)), 0.3) /
                                                       nominal.m);
  const double max_tilt = *dc.options.certification.max_tilt;
  EXPECT_NEAR(r.tilt->a_max, a_g_min * std::tan(max_tilt), 1e-12 * r.tilt->a_max);
  EXPECT_NEAR(r.tilt->a_max, 9.0 * std::cos(0.3) * std::cos(0.3) / nominal.m * std::tan(35.0 * kPi / 180.0), 1e-9);
  // And in certificate.json as `qcd design` writes it.
  const auto r2 = run_qcd("design " + c + " --out " + dir + "/out");
  ASSERT_EQ(r2.status, 0) << r2.output;
  const json cert = json::parse(slurp(dir + "/out/certificate.json"));
  ASSERT_TRUE(cert["tilt_feasibility"].is_object()) << cert["tilt_feasibility"].dump();
  EXPECT_EQ(cert["tilt_feasibility"]["a_max"].get<double>(), r.tilt->a_max);
  EXPECT_EQ(cert["tilt_feasibility"]["x"]["dplus_upper"].get<double>(), r.tilt->x.dplus_upper);
  EXPECT_EQ(cert["tilt_feasibility"]["margin"].get<double>(), dc.options.margin);
  // design.json names every free gain that ends at a bound of the synthesis
  // (here checked against the round's bounds and the gains in the summary).
  const json d = json::parse(slurp(dir + "/out/design.json"));
  ASSERT_TRUE(d["gains_at_bounds"].is_array());
  std::set<std::string> named, expected;
  for (const auto& a : d["gains_at_bounds"]) named.insert(a["gain"].get<std::string>());
  for (int ch = 0; ch < qcd::kChannelCount; ++ch)
    for (int gi = 0; gi < qcd::design::kGainCount; ++gi) {
      const auto& b = r.bounds[std::size_t(ch)][std::size_t(gi)];
      if (!b.free) continue;
      const double v = qcd::design::gain_value(s.final.gains[std::size_t(ch)], qcd::design::Gain(gi));
      if (std::abs(v - b.lower) <= 1e-9 * std::abs(b.lower) || (std::isfinite(b.upper) && std::abs(v - b.upper) <= 1e-9 * std::abs(b.upper)))
        expected.insert(std::string(qcd::design::kGainNames[std::size_t(gi)]) + "_" + std::string(qcd::kChannelNames[std::size_t(ch)]));
    }
  EXPECT_EQ(named, expected);
}

json without_wall_time(const std::string& text) {
  json j = json::parse(text);
  j.erase("wall_seconds");
  return j;
}

TEST(DesignLoop, SameCaseTwiceGivesTheSameFiles) {
  const std::string dir = fresh_dir("design_twice");
  for (const char* out : {"/a", "/b"}) {
    const auto r = run_qcd("design " + kSmall + " --out " + dir + out);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  EXPECT_EQ(without_wall_time(slurp(dir + "/a/design.json")), without_wall_time(slurp(dir + "/b/design.json")));
  EXPECT_EQ(slurp(dir + "/a/gains.yaml"), slurp(dir + "/b/gains.yaml"));
#ifdef QCD_MPIEXEC
  // On two MPI ranks (each round's falsification screen shared): the same files.
  const auto two = qcd::testing::run_qcd_mpi(2, "design " + kSmall + " --out " + dir + "/ranks2");
  ASSERT_EQ(two.status, 0) << two.output;
  EXPECT_EQ(without_wall_time(slurp(dir + "/a/design.json")), without_wall_time(slurp(dir + "/ranks2/design.json")));
  EXPECT_EQ(slurp(dir + "/a/gains.yaml"), slurp(dir + "/ranks2/gains.yaml"));
#endif
  // gains.yaml drops into a case: the designed k_z is loadable.
  EXPECT_NE(slurp(dir + "/a/gains.yaml").find("achieved"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir + "/a/certificate.json"));
  EXPECT_TRUE(fs::exists(dir + "/a/falsification.json"));
  const json d = json::parse(slurp(dir + "/a/design.json"));
  EXPECT_EQ(d["status"], "achieved");
  EXPECT_TRUE(d["binding"].is_null());
  EXPECT_EQ(d["gains"], "gains.yaml");
  // The report flies both gain sets: trajectory 1 and the helix, and the motor-lag sweep.
  const std::string md = slurp(dir + "/a/report.md");
  EXPECT_NE(md.find("Starting and designed gains in flight"), std::string::npos);
  EXPECT_NE(md.find("| helix |"), std::string::npos);
  EXPECT_NE(md.find("| starting | 20 ms |"), std::string::npos);
  EXPECT_NE(md.find("| designed | 20 ms |"), std::string::npos);
  EXPECT_EQ(md.find("Verdict: achieved"), md.find("Verdict"));  // the verdict comes first
  // Under it, how the designed gains fly against the starting ones: the same
  // numbers as the table further down, and the percentage computed from them.
  const std::size_t flight = md.find("In flight on the nominal vehicle");
  ASSERT_NE(flight, std::string::npos);
  EXPECT_LT(flight, md.find("## Rounds"));
  for (const std::string run : {"trajectory 1", "helix"}) {
    const std::regex said(run + R"re( ([0-9.e+-]+) vs ([0-9.e+-]+) \((better|worse) by ([0-9.e+-]+) %\))re");
    const std::regex row("\\| " + run + R"re( \| ([0-9.e+-]+) \| ([0-9.e+-]+) \|)re");
    std::smatch s, t;
    const std::string from_flight = md.substr(flight, md.find('\n', flight) - flight);
    ASSERT_TRUE(std::regex_search(from_flight, s, said)) << run << ": " << from_flight;
    ASSERT_TRUE(std::regex_search(md, t, row)) << run;
    EXPECT_EQ(s[1].str(), t[2].str()) << run << ": designed";
    EXPECT_EQ(s[2].str(), t[1].str()) << run << ": starting";
    const double a = std::stod(s[1].str()), b = std::stod(s[2].str());
    EXPECT_EQ(s[3].str(), a <= b ? "better" : "worse") << run;
    // The report prints 4 significant digits and computes the percentage from
    // the unrounded sums: allow the rounding of a, b (5e-4 each, relative)
    // carried through 100·|a − b|/b, and that of the percentage itself.
    const double p = 100.0 * std::abs(a - b) / b;
    const double carried = 100.0 * (5e-4 * a + 5e-4 * b * a / b) / b;
    EXPECT_NEAR(std::stod(s[4].str()), p, carried + 5e-4 * p) << run;
  }
  EXPECT_NE(md.find("## Final paving"), std::string::npos);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    const std::regex img(R"re(\]\((figures/paving_final_[^)]+\.svg)\))re");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(md, m, img)) << "no final paving figure in the report";
    EXPECT_GT(fs::file_size(dir + "/a/" + m[1].str()), 1000u);
  }
}

/// Whether a run of the 1 m step to (1, 1, 1) keeps x, y and z within
/// 2 % (2 cm) of 1 from t = 8 s to its end, read off the record.
bool settles_by_8s(const qcd::SimResult& result, const qcd::ClosedLoopRecord& r, std::string* why) {
  if (result.status != qcd::SimStatus::ok) {
    *why = "diverged";
    return false;
  }
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] < 8.0) continue;
    for (const int s : {qcd::kX, qcd::kY, qcd::kZ})
      if (std::abs(r.state[k](s) - 1.0) > 0.02) {
        *why = std::string(qcd::kStateNames[std::size_t(s)]) + " = " + std::to_string(r.state[k](s)) + " at t = " +
               std::to_string(r.t[k]);
        return false;
      }
  }
  return true;
}

// The demo (cases/design/paper_robust_short.yaml, what scripts/demo runs):
// it ends `achieved`, and its gains settle trajectory 1 in x, y and z on the
// nominal vehicle with a 20 ms motor lag — checked here on the record of a
// run, not by the loop's falsification — while the seed's Table 2 gains in
// the seed's own form (sign switching, second-order reaching) do not. On the
// 50 s helix (SPEC §4) with the case's disturbances on the nominal vehicle,
// the designed gains' summed RMSE is not above the starting (seed's Table 2)
// gains', computed here from the record's true states and references.
TEST(DesignLoop, DemoIsAchievedAndItsGainsSettleTrajectory1WithA20msMotorLag) {
  const std::string demo = std::string(QCD_SOURCE_DIR) + "/cases/design/paper_robust_short.yaml";
  qcd::app::DesignCase dc = qcd::app::load_design_case(demo);
  dc.options.log = nullptr;
  const qcd::loop::DesignLoopSummary s = qcd::loop::design_loop(dc.options);
  std::printf("%s", s.brief_report().c_str());
  ASSERT_TRUE(s.achieved) << s.binding;
  ASSERT_TRUE(dc.options.certification.scenario.has_value());

  qcd::verify::FalsifyOptions fo;
  fo.scenario = *dc.options.certification.scenario;
  fo.scenario.plant = qcd::paper_params();
  fo.scenario.plant.actuator.motor_lag = 0.02;
  fo.scenario.trajectory = qcd::StepTrajectory(qcd::Vec3<double>(0, 0, 0), qcd::Vec3<double>(1, 1, 1),
                                               std::get<qcd::StepTrajectory>(fo.scenario.trajectory).smoothing_time());
  fo.scenario.controller = s.final;
  qcd::ClosedLoopRecord designed;
  std::string why;
  const qcd::SimResult rd = qcd::verify::record_at(fo, {}, &designed);
  EXPECT_TRUE(settles_by_8s(rd, designed, &why)) << "designed gains: " << why;

  fo.scenario.controller = qcd::seed_controller_config(qcd::ControllerType::pfoid_smc_bs);
  ASSERT_EQ(fo.scenario.controller.switching, qcd::Switching::sign);
  ASSERT_EQ(fo.scenario.controller.reaching, qcd::Reaching::second_order);
  qcd::ClosedLoopRecord seed;
  const qcd::SimResult rs = qcd::verify::record_at(fo, {}, &seed);
  EXPECT_FALSE(settles_by_8s(rs, seed, &why)) << "the seed's gains settle";
  std::printf("seed's gains with T_m = 20 ms: %s\n", why.c_str());

  const auto helix_summed_rmse = [&](const qcd::ControllerConfig<double>& gains) {
    qcd::verify::FalsifyOptions h;
    h.scenario = *dc.options.certification.scenario;
    h.scenario.trajectory = qcd::HelixTrajectory(1.0, 0.5, 0.1, 0.0);
    h.scenario.sim.duration = 50.0;
    h.scenario.controller = gains;
    qcd::ClosedLoopRecord r;
    const qcd::SimResult res = qcd::verify::record_at(h, {}, &r);
    EXPECT_EQ(res.status, qcd::SimStatus::ok);
    double sum = 0.0;
    for (int c = 0; c < qcd::kChannelCount; ++c) {
      double sq = 0.0;
      for (std::size_t k = 0; k < r.size(); ++k) {
        const double e = r.ref[std::size_t(c)][k] - r.state[k](qcd::kChannelState[std::size_t(c)]);
        sq += e * e;
      }
      sum += std::sqrt(sq / double(r.size()));
    }
    return sum;
  };
  const double helix_start = helix_summed_rmse(s.initial), helix_designed = helix_summed_rmse(s.final);
  std::printf("helix summed RMSE: starting gains %.5f, designed %.5f\n", helix_start, helix_designed);
  EXPECT_LE(helix_designed, helix_start);

  // SPEC §14: the demo's controller file (as `qcd design` writes it), flown by
  // `qcd simulate` in the demo case (its controller section replaced by the
  // file), gives the design's own trajectory-1 flight bit for bit.
  const std::string dir = fresh_dir("design_demo_controller_file");
  std::ofstream(dir + "/gains.yaml") << qcd::app::controller_file_yaml(qcd::app::designed_controller_file(s, dc), "demo");
  std::string text = slurp(demo);
  const std::size_t from = text.find("controller:\n"), to = text.find("trajectory:");
  ASSERT_NE(from, std::string::npos);
  std::ofstream(dir + "/t1.yaml") << text.substr(0, from) + "controller: gains.yaml\n" + text.substr(to);
  const auto sim = run_qcd("simulate " + dir + "/t1.yaml --no-plots --out " + dir + "/t1");
  ASSERT_EQ(sim.status, 0) << sim.output;
  qcd::app::Case after = dc.certify.simulation;
  after.closed_loop->controller = s.final;
  const qcd::app::ClosedLoopOutcome flown = qcd::app::run_closed_loop_case(after);
  const json summary = json::parse(slurp(dir + "/t1/summary.json"));
  EXPECT_EQ(summary["metrics"], qcd::app::metrics_json(flown.metrics));
  EXPECT_EQ(summary["status"], "ok");
}

TEST(DesignLoop, BadDesignSectionExitsTwoNamingTheKey) {
  const std::string dir = fresh_dir("design_bad");
  // `line` added to the design section: exit 2, the message names `key` and
  // what was `expected`, and nothing is written.
  const auto expect_refused = [&](const std::string& tag, const std::string& line, const std::string& key,
                                  const std::string& expected) {
    const std::string c = variant({{"design:\n  max_rounds: 3", "design:\n  max_rounds: 3\n  " + line}},
                                  dir + "/" + tag + ".yaml");
    const std::string out = dir + "/out_" + tag;
    const auto r = run_qcd("design " + c + " --out " + out);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(key), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  };
  expect_refused("form", "form: bogus", "form", "energy or seed");
  expect_refused("target", "settle_target: 1.5", "settle_target", "(0, 1]");
}

}  // namespace
