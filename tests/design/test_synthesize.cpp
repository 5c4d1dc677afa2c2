// Gain synthesis and fitting (issue 5). Every number checked here comes from
// something other than the code under test: the generating parameters of
// synthetic data, central differences, the SPEC §8 inequalities recomputed
// from the vehicle's l and J, and the seed's Table 2 gains simulated by the
// same closed loop at the scenarios' own step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "core/closed_loop.hpp"
#include "design/design_cost.hpp"
#include "design/fit.hpp"
#include "design/synthesize.hpp"

namespace qcd::design {
namespace {

DisturbanceOptions quiet() {
  DisturbanceOptions d;
  d.aero_amplitude = d.sensor_amplitude = d.external_scale = 0.0;
  return d;
}

ControllerConfig<double> smooth_seed() {
  ControllerConfig<double> c = seed_controller_config(ControllerType::pfoid_smc_bs);
  c.switching = Switching::tanh;
  c.boundary_layer = 1.0;
  c.fractional.tolerance = 1e-6;
  return c;
}

ParameterSpace nothing_free(const ControllerConfig<double>& c) {
  ParameterSpace s;
  s.initial = c;
  for (auto& ch : s.gains)
    for (auto& b : ch) b = {false, 0.0, 1e3};
  s.enforce_stability = false;
  return s;
}

// ---------------------------------------------------------------------------
// Fit: recorded data from the simulator with known gains and orders.

// Known gains: well damped in z (λ·kd > 1, unlike the seed's z), the seed's
// ψ gains. The reference steps z by 0.5 m and ψ by 0.3 rad and keeps x, y at
// 0: no tilt, so the tilt limit and its anti-windup switch (kinks of the
// cost) stay inactive and the response is smooth in every fitted parameter.
// Free: kp and ki of z and ψ and the shared orders a, b (6 parameters).
struct Truth {
  double a = 0.8, b = 0.65;
  double z_kp = 6.0, z_ki = 1.0, x_kp = 8.0, x_ki = 0.88;  // x_*: the ψ channel
};

const char* const kFitNames[] = {"psi.kp", "psi.ki", "z.kp", "z.ki", "a", "b"};

FitOptions fit_problem(double noise_sigma, unsigned seed) {
  const Truth truth;
  ControllerConfig<double> real = smooth_seed();
  for (auto& g : real.gains) {
    g.a = truth.a;
    g.b = truth.b;
  }
  ChannelGains<double>& gz = real.gains[kChZ];
  gz.kd = gz.kf = 0.5;
  gz.lambda = 3.0;
  gz.k = 10.0;
  gz.kp = truth.z_kp;
  gz.ki = truth.z_ki;
  real.gains[kChPsi].kp = truth.x_kp;
  real.gains[kChPsi].ki = truth.x_ki;

  FitOptions o;
  o.plant = paper_params();
  o.reference = StepTrajectory(Vec3<double>::Zero(), Vec3<double>(0.0, 0.0, 0.5), 0.0, 0.3);
  o.disturbances = quiet();
  o.sim.dt_ctrl = 2e-3;
  o.sim.duration = 4.0;
  // The recorded response: every control instant of the true closed loop.
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  DisturbanceModel<double> none(o.disturbances, o.plant);
  const auto ref = [&](double t) { return to_flight_reference(evaluate(o.reference, t)); };
  run_closed_loop(o.plant, real, ref, none, o.sim, Vec12<double>(Vec12<double>::Zero()), [&](const ClosedLoopView<double>& v) {
    o.data.t.push_back(v.step.t);
    Vec12<double> x = v.step.state.head<12>();
    if (noise_sigma > 0.0 && v.step.t > 0.0)
      for (int i = 0; i < 12; ++i) x(i) += noise_sigma * noise(rng);
    o.data.states.push_back(x);
  });
  // Start: a = b = 0.5, the four gains off by +50 % / −50 %.
  ControllerConfig<double> start = real;
  for (auto& g : start.gains) g.a = g.b = 0.5;
  start.gains[kChZ].kp *= 1.5;
  start.gains[kChZ].ki *= 0.5;
  start.gains[kChPsi].kp *= 0.5;
  start.gains[kChPsi].ki *= 1.5;
  o.space = nothing_free(start);
  o.space.gains[kChZ][int(Gain::kp)].free = o.space.gains[kChZ][int(Gain::ki)].free = true;
  o.space.gains[kChPsi][int(Gain::kp)].free = o.space.gains[kChPsi][int(Gain::ki)].free = true;
  o.space.order_a.free = o.space.order_b.free = true;
  o.states = {kZ, kZDot, kPsi, kPsiDot};
  o.sigma.fill(noise_sigma > 0 ? noise_sigma : 1.0);
  o.sigma_known = false;
  o.max_iterations = 40;
  o.function_tolerance = 1e-14;
  o.progress = std::getenv("QCD_PROGRESS") != nullptr;
  return o;
}

std::vector<double> true_values() {
  const Truth t;
  return {t.x_kp, t.x_ki, t.z_kp, t.z_ki, t.a, t.b};
}

TEST(Fit, RecoversOrdersAndGainsNoiseFree) {
  const FitOptions o = fit_problem(0.0, 1);
  const FitSummary s = fit(o);
  ASSERT_EQ(s.names.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(s.names[i], kFitNames[i]);
  std::printf("fit noise-free: %zu iterations, cost %.3g -> %.3g, Jacobian check %.2g (%s)\n", s.iterations.size(),
              s.initial_cost, s.final_cost, s.gradient_check.worst_relative_difference, s.gradient_check.worst_parameter.c_str());
  const auto truth = true_values();
  for (std::size_t i = 0; i < truth.size(); ++i) {
    std::printf("  %-5s start %.4f  fitted %.6f  true %.4f  rel.err %.2e\n", s.names[i].c_str(), s.initial_values[i],
                s.values[i], truth[i], std::abs(s.values[i] / truth[i] - 1.0));
    EXPECT_LT(std::abs(s.values[i] / truth[i] - 1.0), 0.01) << s.names[i];
  }
  // The AD Jacobian against central differences (a second method).
  ASSERT_TRUE(s.gradient_check.done);
  EXPECT_LT(s.gradient_check.worst_relative_difference, 1e-4);
}

TEST(Fit, TrueValuesWithinReportedUncertaintyWithNoise) {
  const double sigma = 2e-3;  // m, m/s, rad on every fitted state
  const FitOptions o = fit_problem(sigma, 7);
  const FitSummary s = fit(o);
  ASSERT_TRUE(s.covariance_ok);
  const auto truth = true_values();
  // Scale estimate: the residuals are the added noise, so σ̂ ≈ 1 in units of σ.
  EXPECT_NEAR(s.residual_scale, 1.0, 0.05);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double z = (s.values[i] - truth[i]) / s.std[i];
    std::printf("  %-5s fitted %.6f ± %.2e  true %.4f  (%.2f σ)\n", s.names[i].c_str(), s.values[i], s.std[i], truth[i], z);
    EXPECT_LT(std::abs(z), 3.0) << s.names[i];
    EXPECT_GT(s.std[i], 0.0);
  }
}

// ---------------------------------------------------------------------------
// The reparameterisation keeps SPEC §8's nominal inequalities for every raw vector.

TEST(Parameterisation, EveryRawVectorSatisfiesTheNominalInequalities) {
  ParameterSpace s = nothing_free(smooth_seed());
  s.enforce_stability = true;
  s.margin = 0.05;
  s.d_plus << 2.9, 2.9, 2.7, 4.2, 5.0, 5.0;
  for (int c = 0; c < kChannelCount; ++c)
    for (int g = 0; g < kGainCount; ++g) s.gains[std::size_t(c)][std::size_t(g)] = {true, g == int(Gain::kd) || g >= 6 ? 0.01 : 0.0, g == int(Gain::lambda) && c == kChZ ? 50.0 : 100.0};
  s.gains[kChPhi][int(Gain::lambda)].upper = std::numeric_limits<double>::infinity();  // softplus branch
  const Parameterisation p(s);
  const QuadParams v = paper_params();
  const double beta[6] = {v.l / v.Jxx, v.l / v.Jyy, 1.0 / v.Jzz, 1.0, 1.0, 1.0};
  std::mt19937_64 rng(3);
  const auto lo = p.raw_lower(), hi = p.raw_upper();
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> raw(std::size_t(p.size()));
    for (int i = 0; i < p.size(); ++i) {
      const double l = std::isfinite(lo[std::size_t(i)]) ? lo[std::size_t(i)] : -30.0;
      const double h = std::isfinite(hi[std::size_t(i)]) ? hi[std::size_t(i)] : 30.0;
      raw[std::size_t(i)] = std::uniform_real_distribution<double>(l, h)(rng);
    }
    const ControllerConfig<double> c = p.config<double>(raw.data());
    for (int ch = 0; ch < kChannelCount; ++ch) {
      const auto& g = c.gains[std::size_t(ch)];
      ASSERT_GT(g.lambda * beta[ch] * g.kd, 1.0) << kChannelNames[std::size_t(ch)];
      ASSERT_GT(g.k * beta[ch], s.d_plus(ch)) << kChannelNames[std::size_t(ch)];
      ASSERT_LE(g.lambda, s.gains[std::size_t(ch)][int(Gain::lambda)].upper);
      ASSERT_GE(g.lambda, 0.0);
    }
  }
}

TEST(Parameterisation, RejectsInfeasibleAndOutOfBoundSpecs) {
  std::string why;
  ParameterSpace s = nothing_free(smooth_seed());
  s.gains[kChX][int(Gain::kp)] = {true, 2.0, 1.0};
  EXPECT_FALSE(s.is_valid(&why));
  EXPECT_NE(why.find("x.kp"), std::string::npos) << why;
  s = nothing_free(smooth_seed());
  s.gains[kChX][int(Gain::kp)] = {true, 0.0, 10.0};
  s.gains[kChY][int(Gain::ki)] = {false, 2.0, 3.0};  // fixed at 0.86, outside
  EXPECT_FALSE(s.is_valid(&why));
  EXPECT_NE(why.find("y.ki"), std::string::npos) << why;
  // λ_z ≤ 5 cannot exceed 1.05/(β kd) with kd ≤ 0.1 (β_z = 1): no feasible point.
  s = nothing_free(smooth_seed());
  s.enforce_stability = true;
  s.gains[kChZ][int(Gain::lambda)] = {true, 0.0, 5.0};
  s.gains[kChZ][int(Gain::kd)] = {true, 0.01, 0.1};
  for (int c = 0; c < kChannelCount; ++c)
    if (c != kChZ) s.gains[std::size_t(c)][int(Gain::lambda)].free = true;
  s.gains[kChZ][int(Gain::k)].free = true;
  EXPECT_FALSE(s.is_valid(&why));
  EXPECT_NE(why.find("infeasible"), std::string::npos) << why;
}

// ---------------------------------------------------------------------------
// Synthesis (reduced version of the benchmark; the full one is bench_synthesize).

DesignScenario scenario(const std::string& name, ReferenceTrajectory traj, double duration, double gust_start, std::uint64_t seed) {
  DesignScenario s;
  s.name = name;
  s.plant = paper_params();
  s.trajectory = std::move(traj);
  s.sim.duration = duration;
  s.sim.dt_ctrl = 1e-3;
  s.disturbances.aero_amplitude = 1.0;
  s.disturbances.sensor_amplitude = 1.0;
  s.disturbances.external_scale = 0.1;
  s.disturbances.seed = seed;
  s.disturbances.gust.enabled = true;
  s.disturbances.gust.start = gust_start;
  return s;
}

TEST(Synthesis, BeatsSeedGainsOnTrajectory1AndHelixAndKeepsInequalities) {
  SynthesisOptions o;
  o.space = nothing_free(smooth_seed());
  o.space.enforce_stability = true;
  o.space.d_plus << 2.9, 2.9, 2.7, 4.2, 5.0, 5.0;
  // Reduced for test time: kp, ki, kd, λ, k of x, y, z and the orders free
  // (17 parameters, Jet width 18), attitude gains fixed at the seed's; short
  // runs at a 2 ms design period (at 4 ms the seed's attitude loop with Φ = 1
  // is at the discrete boundary-layer limit and its sensitivities explode);
  // ten iterations, the tracking errors normalised by their RMSE at the start
  // (the cost then aims at the summed RMSE compared below). The full problem
  // is bench_synthesize.
  for (int c : {kChX, kChY, kChZ})
    for (Gain g : {Gain::kp, Gain::ki, Gain::kd, Gain::lambda, Gain::k})
      o.space.gains[std::size_t(c)][std::size_t(g)] = {true, g == Gain::kd ? 0.01 : 0.0, 100.0};
  o.space.order_a.free = o.space.order_b.free = true;
  o.scenarios.push_back(scenario("t1_wind", StepTrajectory(Vec3<double>::Zero(), Vec3<double>(1, 1, 1), 0.0), 6.0, 3.0, 2));
  o.scenarios.push_back(scenario("helix_wind", HelixTrajectory(), 8.0, 4.0, 4));
  o.dt_ctrl = 2e-3;
  o.samples = 100;
  o.fractional_tolerance = 1e-4;
  o.weights.normalise_tracking = true;
  o.max_iterations = 10;
  o.check_gradient = true;
  o.progress = std::getenv("QCD_PROGRESS") != nullptr;
  const SynthesisSummary s = synthesize(o);
  ASSERT_TRUE(s.usable) << s.termination;
  ASSERT_TRUE(s.gradient_check.done);
  std::printf("Jacobian vs central differences: worst relative difference %.3g (%s)\n",
              s.gradient_check.worst_relative_difference, s.gradient_check.worst_parameter.c_str());
  EXPECT_LT(s.gradient_check.worst_relative_difference, 1e-2);
  if (o.progress) std::printf("%s\n", s.full_report.c_str());
  double before = 0.0, after = 0.0;
  for (std::size_t i = 0; i < s.before.size(); ++i) {
    before += s.before[i].summed_rmse;
    after += s.after[i].summed_rmse;
    std::printf("  %-10s summed RMSE seed %.4f  synthesised %.4f\n", s.before[i].name.c_str(), s.before[i].summed_rmse,
                s.after[i].summed_rmse);
  }
  std::printf("synthesis (reduced): %zu iterations, cost %.4g -> %.4g, summed RMSE %.4f -> %.4f (%.1f %% lower), %.1f s\n",
              s.iterations.size(), s.initial_cost, s.final_cost, before, after, 100 * (1 - after / before), s.seconds);
  EXPECT_LT(s.final_cost, s.initial_cost);
  // Issue 5's goal: at least 30 % below the seed's gains (measured 35.5 %,
  // 2026-12-14; 12.9 % with the unnormalised cost, whose squares the z
  // channel's 0.6 m RMSE dominates).
  EXPECT_LT(after, 0.7 * before);
  // SPEC §8 at the nominal vehicle, recomputed from l and J (not from the library's β).
  const QuadParams v = paper_params();
  const double beta[6] = {v.l / v.Jxx, v.l / v.Jyy, 1.0 / v.Jzz, 1.0, 1.0, 1.0};
  for (int c = 0; c < kChannelCount; ++c) {
    const auto& g = s.final.gains[std::size_t(c)];
    EXPECT_GT(g.lambda, 1.0 / (beta[c] * g.kd)) << kChannelNames[std::size_t(c)];
    EXPECT_GT(g.k, o.space.d_plus(c) / beta[c]) << kChannelNames[std::size_t(c)];
  }
  // The seed's own z gains violate λ > 1/kd (2 < 1/0.11): the start was lifted.
  EXPECT_LT(smooth_seed().gains[kChZ].lambda, 1.0 / smooth_seed().gains[kChZ].kd);
}

}  // namespace
}  // namespace qcd::design

namespace qcd::design {
namespace {

// Invalid options are a reported result, not an exception (issue 21): no
// free parameter for synthesis, a negative iteration count for a fit.
TEST(Synthesis, InvalidOptionsAreAResultNotAnException) {
  SynthesisOptions o;
  o.space = nothing_free(smooth_seed());
  SynthesisSummary s;
  EXPECT_NO_THROW(s = synthesize(o));
  EXPECT_FALSE(s.usable);
  EXPECT_EQ(s.termination, "invalid options: no free parameter: free at least one gain or order");
  EXPECT_TRUE(s.iterations.empty());
  FitOptions f = fit_problem(0.0, 1);
  f.max_iterations = -1;
  FitSummary fs;
  EXPECT_NO_THROW(fs = fit(f));
  EXPECT_FALSE(fs.usable);
  EXPECT_EQ(fs.termination.rfind("invalid options: ", 0), 0u) << fs.termination;
}

}  // namespace
}  // namespace qcd::design
