// Parameter identification (issue 6) on synthetic logs from the core
// rigid-body model with known parameters: exact recovery without noise,
// standard errors that cover the truth with noise, rank deficiency detected.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "design/identify.hpp"
#include "tests/design/test_identify_synthetic.hpp"

namespace qcd::design {
namespace {

using test::SyntheticOptions;
using test::synthetic_log;
using test::synthetic_options;
using test::synthetic_truth;

TEST(Identify, NoiseFreeRecoveryToOneMillionth) {
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so;
  so.duration = 3.0;
  so.substeps = 4;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o = synthetic_options(truth);
  o.loss = RobustLoss::none;
  o.noise_sigma = Vec4<double>(1e-3, 1e-3, 1e-3, 1e-2);
  o.function_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  for (const auto& e : s.parameters) {
    const double truth_v = get_param(truth, e.id);
    EXPECT_NEAR(e.value, truth_v, 1e-6 * std::abs(truth_v)) << e.name;
    EXPECT_TRUE(e.identifiable) << e.name;
  }
}


TEST(Identify, NoisyEstimatesWithinThreeStandardErrors) {
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so;
  so.seed = 7;
  so.duration = 4.0;
  so.substeps = 4;
  so.sigma_gyro = 0.02;
  so.sigma_acc = 0.3;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o = synthetic_options(truth);
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.covariance_ok) << s.covariance_message;
  for (const auto& e : s.parameters) {
    const double truth_v = get_param(truth, e.id);
    ASSERT_TRUE(e.identifiable) << e.name;
    ASSERT_GT(e.std, 0.0) << e.name;
    EXPECT_LT(std::abs(e.value - truth_v), 3.0 * e.std) << e.name << " = " << e.value << " +- " << e.std << ", truth " << truth_v;
  }
  // The noise levels estimated from the data (robust second differences) match the σ the log was made with.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.signals[i].sigma, so.sigma_gyro, 0.05 * so.sigma_gyro) << s.signals[i].name;
  EXPECT_NEAR(s.signals[3].sigma, so.sigma_acc, 0.05 * so.sigma_acc);
  // Whitened residuals of a correct model with correct σ have unit variance.
  EXPECT_NEAR(s.residual_variance, 1.0, 0.05);
}

TEST(Identify, NinetyFivePercentIntervalsCoverTheTruth) {
  const QuadParams truth = synthetic_truth();
  int covered = 0, total = 0;
  std::vector<int> per_param(8, 0);
  for (unsigned seed = 1; seed <= 50; ++seed) {
    SyntheticOptions so;
    so.seed = 1000 + seed;
    so.duration = 1.6;
    so.gaps = {0.5};
    so.cutoffs = {1.1};
    so.sigma_gyro = 0.02;
    so.sigma_acc = 0.3;
    const FlightLog log = synthetic_log(truth, so);
    IdentificationOptions o = synthetic_options(truth);
    o.max_iterations = 20;
    const IdentificationSummary s = identify(log, o);
    ASSERT_TRUE(s.ok) << s.message;
    for (std::size_t i = 0; i < s.parameters.size(); ++i) {
      const auto& e = s.parameters[i];
      const double v = get_param(truth, e.id);
      const bool in = e.identifiable && e.ci_low <= v && v <= e.ci_high;
      covered += in;
      per_param[i] += in;
      ++total;
    }
  }
  const double coverage = double(covered) / total;
  std::printf("95%% interval coverage over 50 logs: %d of %d = %.3f; per parameter:", covered, total, coverage);
  for (int c : per_param) std::printf(" %d", c);
  std::printf("\n");
  EXPECT_GE(coverage, 0.85);
  EXPECT_LE(coverage, 1.0);
}

TEST(Identify, YawOnlyDataDetermineOnlyKtauOverJzz) {
  // Yaw-only excitation, no rotor inertia: ω̇z = K_τ Σ dir f / Jzz, so only the
  // ratio K_τ/Jzz is in the data; Jxx gets no excitation at all.
  QuadParams truth = synthetic_truth();
  truth.Jr = 0.0;
  SyntheticOptions so;
  so.roll_pitch_rate = 0.0;
  so.substeps = 4;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o;
  o.vehicle = truth;
  for (IdentParam id : {IdentParam::c1, IdentParam::K_tau, IdentParam::Jzz, IdentParam::Jxx}) {
    FreeParameter f;
    f.id = id;
    f.initial = get_param(truth, id) * 1.2;
    f.lower = 0.0;
    o.free.push_back(f);
  }
  o.noise_sigma = Vec4<double>(1e-3, 1e-3, 1e-3, 1e-2);
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  const auto& c1 = s.parameters[0];
  EXPECT_TRUE(c1.identifiable);
  EXPECT_NEAR(c1.value, truth.actuator.c1, 1e-6 * truth.actuator.c1);
  EXPECT_FALSE(s.parameters[1].identifiable);
  EXPECT_FALSE(s.parameters[2].identifiable);
  EXPECT_FALSE(s.parameters[3].identifiable);
  EXPECT_TRUE(std::isnan(s.parameters[1].std));
  bool found_pair = false, found_jxx = false;
  for (const auto& u : s.unidentifiable) {
    if (u.names == std::vector<std::string>{"K_tau", "Jzz"}) {
      found_pair = true;
      EXPECT_EQ(u.combination, "K_tau/Jzz");
      const double ratio = truth.layout.yaw_per_thrust / truth.Jzz;
      EXPECT_NEAR(u.value, ratio, 1e-6 * ratio);
      EXPECT_GT(u.std, 0.0);
      EXPECT_LT(u.std, 1e-3 * ratio);
    }
    if (u.names == std::vector<std::string>{"Jxx"}) found_jxx = true;
  }
  EXPECT_TRUE(found_pair) << "the K_tau/Jzz pair must be reported";
  EXPECT_TRUE(found_jxx) << "Jxx must be reported as not informed";
}

TEST(Identify, YawOnlyDataNameKtauOverJzzWhateverElseIsFree) {
  // Yaw-only data with the actuator, all three inertias and the torque
  // biases free: roll and pitch see only the biases, so the inertias and K_τ
  // scale together along one exact null direction (a set of four); the data
  // still fix K_τ/Jzz through the yaw equation, and the tool must name it
  // rather than report either part identifiable (issue 18).
  QuadParams truth = synthetic_truth();
  truth.Jr = 0.0;
  SyntheticOptions so;
  so.roll_pitch_rate = 0.0;
  so.substeps = 4;
  so.sigma_gyro = 0.01;
  so.sigma_acc = 0.1;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o;
  o.vehicle = truth;
  for (IdentParam id : {IdentParam::T_m, IdentParam::c1, IdentParam::c2, IdentParam::K_tau, IdentParam::Jzz, IdentParam::Jxx,
                        IdentParam::Jyy, IdentParam::tau_bx, IdentParam::tau_by, IdentParam::tau_bz}) {
    FreeParameter f;
    f.id = id;
    const double v = get_param(truth, id);
    f.initial = v * 1.2;
    f.lower = v == 0.0 ? -1e-3 : 0.0;
    if (v == 0.0) f.upper = 1e-3;
    o.free.push_back(f);
  }
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  for (const auto& e : s.parameters)
    if (e.name == "K_tau" || e.name == "Jzz") {
      EXPECT_FALSE(e.identifiable) << e.name << " alone is not in the data";
      EXPECT_TRUE(std::isnan(e.std)) << e.name;
    }
  const double ratio = truth.layout.yaw_per_thrust / truth.Jzz;
  bool named = false;
  for (const auto& u : s.unidentifiable)
    if (u.combination == "K_tau/Jzz") {
      named = true;
      EXPECT_NEAR(u.value, ratio, 0.01 * ratio);
      EXPECT_LT(u.std, 0.01 * ratio);
      EXPECT_LT(std::abs(u.value - ratio), 4.0 * u.std);
    }
  EXPECT_TRUE(named) << "the combination K_tau/Jzz must be named";
}

/// The synthetic options with the torque bias and the command delay free as well.
IdentificationOptions options_with_terms(const QuadParams& truth) {
  IdentificationOptions o = synthetic_options(truth);
  for (IdentParam id : {IdentParam::tau_bx, IdentParam::tau_by, IdentParam::tau_bz}) {
    FreeParameter f;
    f.id = id;
    f.initial = 0.0;
    f.lower = -1e-3;
    f.upper = 1e-3;
    o.free.push_back(f);
  }
  FreeParameter d;
  d.id = IdentParam::delay;
  d.initial = 0.0;
  d.lower = 0.0;
  d.upper = 0.05;
  o.free.push_back(d);
  return o;
}

TEST(Identify, TorqueBiasAndDelayRecoveredWhenTheModelMatches) {
  // The plant gets, over each log step, the mean of the command held
  // `delay` earlier (the identification model's input), plus a constant
  // body torque: noise-free recovery of all twelve parameters.
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so;
  so.duration = 3.0;
  so.substeps = 4;
  so.torque_bias = Vec3<double>(3.0e-5, -6.0e-5, 2.0e-5);
  so.delay = 0.0125;
  so.delay_as_step_mean = true;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o = options_with_terms(truth);
  o.loss = RobustLoss::none;
  o.noise_sigma = Vec4<double>(1e-3, 1e-3, 1e-3, 1e-2);
  o.function_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  ModelTerms terms;
  terms.torque_bias = so.torque_bias;
  terms.delay = so.delay;
  for (const auto& e : s.parameters) {
    const double truth_v = get_param(truth, terms, e.id);
    EXPECT_NEAR(e.value, truth_v, 1e-6 * std::abs(truth_v)) << e.name;
  }
}

TEST(Identify, DelayOfASwitchingInputWithinOneLogStep) {
  // The plant's input switches `delay` after each logged command, inside a
  // log step (resolved to 1/16 of a step); the model's step mean differs
  // from it by less than a step's worth of timing.
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so;
  so.duration = 3.0;
  so.substeps = 16;
  so.torque_bias = Vec3<double>(3.0e-5, -6.0e-5, 2.0e-5);
  so.delay = 0.0125;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o = options_with_terms(truth);
  o.loss = RobustLoss::none;
  o.noise_sigma = Vec4<double>(1e-3, 1e-3, 1e-3, 1e-2);
  const IdentificationSummary s = identify(log, o);
  std::printf("%s\n", s.brief_report().c_str());
  ASSERT_TRUE(s.ok) << s.message;
  const double d = s.fitted_terms.delay;
  std::printf("delay: fitted %.6f s, truth %.6f s, median log step %.6f s\n", d, so.delay, s.median_step);
  EXPECT_LT(std::abs(d - so.delay), s.median_step);
}

TEST(Identify, SegmentsNeverSpanGapsOrMotorCutoffs) {
  SyntheticOptions so;
  so.gaps = {0.5, 1.1};
  so.cutoffs = {0.8, 1.9};
  const FlightLog log = synthetic_log(synthetic_truth(), so);
  IdentificationOptions o;
  o.vehicle = synthetic_truth();
  const auto segs = cut_segments(log, o);
  const double med = median_step(log);
  EXPECT_NEAR(med, 1e-3, 5e-5);
  double covered = 0.0;
  for (const auto& seg : segs) {
    for (std::size_t k = seg.begin; k < seg.end; ++k) {
      EXPECT_GT(log.command[k].maxCoeff(), 0.0) << "sample " << k << " has all motors off";
      if (k > seg.begin) {
        EXPECT_LE(log.t[k] - log.t[k - 1], 3.0 * med);
      }
    }
    const double len = log.t[seg.end - 1] - log.t[seg.begin];
    EXPECT_LT(len, 0.3);
    covered += len;
  }
  // 3 s minus two 40 ms cut-offs, minus one step per cut.
  EXPECT_NEAR(covered, 3.0 - 0.08, 0.03);
  // Every gap and cut-off ends a segment: 2 gaps + 2 cut-offs split the log in 5 runs.
  int cuts = 0;
  for (std::size_t i = 1; i < segs.size(); ++i)
    if (log.t[segs[i].begin] - log.t[segs[i - 1].end - 1] > 3.0 * med) ++cuts;
  EXPECT_EQ(cuts, 4);
}

TEST(Identify, NoiseEstimateOfWhiteNoiseOnASmoothSignal) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  std::vector<std::vector<double>> pieces(3);
  for (auto& p : pieces)
    for (int k = 0; k < 5000; ++k) p.push_back(std::sin(2.0 * M_PI * 3.0 * k * 1e-3) + g(rng));
  // The MAD of normal data has a relative standard error of about 1.1/√n.
  EXPECT_NEAR(estimate_noise_sigma(pieces), 0.05, 0.05 * 0.05);
}

TEST(Identify, SegmentJacobianMatchesCentralDifferences) {
  // The autodiff (Jet) Jacobian of one segment's robustified output-error
  // residuals against central differences of the double evaluation.
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so;
  so.duration = 0.25;
  so.gaps = {};
  so.cutoffs = {};
  so.sigma_gyro = 0.05;
  so.sigma_acc = 0.5;
  const FlightLog log = synthetic_log(truth, so);
  IdentificationOptions o = synthetic_options(truth);
  o.loss = RobustLoss::huber;
  o.loss_scale = 1.0;  // many residuals beyond the Huber corner
  const Segment seg{0, log.size(), 0};
  const Vec4<double> sigma(0.05, 0.05, 0.05, 0.5);
  std::vector<double> x = {1.0, -0.5, 0.3, 0.4, 0.45, 0.5, 0.55};
  for (const auto& f : o.free) x.push_back(f.initial);
  std::vector<double> r;
  Eigen::MatrixXd jac;
  for (RobustLoss loss : {RobustLoss::none, RobustLoss::huber, RobustLoss::cauchy}) {
    o.loss = loss;
    segment_residuals(log, seg, o, sigma, x, &r, &jac);
    ASSERT_EQ(jac.cols(), long(x.size()));
    ASSERT_EQ(jac.rows(), long(r.size()));
    for (std::size_t c = 0; c < x.size(); ++c) {
      const double h = 1e-6 * std::max(std::abs(x[c]), 1e-3);
      std::vector<double> xp = x, xm = x, rp, rm;
      xp[c] += h;
      xm[c] -= h;
      segment_residuals(log, seg, o, sigma, xp, &rp, nullptr);
      segment_residuals(log, seg, o, sigma, xm, &rm, nullptr);
      double worst = 0.0, scale = 0.0;
      for (std::size_t k = 0; k < r.size(); ++k) {
        const double fd = (rp[k] - rm[k]) / (2 * h);
        worst = std::max(worst, std::abs(fd - jac(long(k), long(c))));
        scale = std::max(scale, std::abs(jac(long(k), long(c))));
      }
      EXPECT_LT(worst, 1e-5 * scale + 1e-9) << "column " << c << " loss " << int(loss);
    }
  }
}

}  // namespace
}  // namespace qcd::design
