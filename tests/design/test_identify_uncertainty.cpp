// Identification's uncertainty and prediction (issue 18) on synthetic logs
// whose truth is known: the segment block bootstrap covers the truth under
// coloured measurement noise and unmeasured torque disturbances (where the
// Gauss–Newton intervals, which assume white residuals, do not), and the
// open-loop prediction on held-out data ranks the fitted set beside the
// truth, ahead of "hold" and of a wrong set.
#include <gtest/gtest.h>

#include <cstdio>

#include "design/identify.hpp"
#include "tests/design/test_identify_synthetic.hpp"

namespace qcd::design {
namespace {

using test::SyntheticOptions;
using test::synthetic_log;
using test::synthetic_options;
using test::synthetic_truth;

/// A 6-s excitation log with coloured gyro/accelerometer noise and a
/// Gauss–Markov torque disturbance; different for every seed.
SyntheticOptions noisy_flight(unsigned seed) {
  SyntheticOptions so;
  so.seed = 5000 + seed;
  so.duration = 6.0;
  so.gaps = {1.3, 3.1, 4.4};
  so.cutoffs = {2.2};
  so.sigma_gyro = 0.02;
  so.sigma_acc = 0.3;
  so.noise_rho = 0.8;             // ≈ 5 ms correlation at 1 kHz
  so.torque_noise = 1.0e-4;       // N·m, about 4 % of the control torques
  so.torque_noise_time = 0.02;    // s
  return so;
}

struct Coverage {
  int boot = 0, gn = 0, total = 0;
};

Coverage coverage_over(int replicates, const SyntheticOptions& (*make)(unsigned, SyntheticOptions*),
                       std::vector<double>* validation_gap = nullptr) {
  const QuadParams truth = synthetic_truth();
  Coverage c;
  for (int r = 1; r <= replicates; ++r) {
    SyntheticOptions so;
    make(unsigned(r), &so);
    const FlightLog log = synthetic_log(truth, so);
    IdentificationOptions o = synthetic_options(truth);
    o.max_iterations = 30;
    // Whitened by the spread of a first fit's residuals, as the shipped cases
    // are: second differences see little of coloured noise and nothing of
    // the process noise, and would put every residual in Huber's linear part.
    o.noise_from_residuals = true;
    o.bootstrap_replicates = 400;
    o.bootstrap_block = 0.4;
    o.bootstrap_seed = unsigned(r);
    const IdentificationSummary s = identify(log, o);
    EXPECT_TRUE(s.ok) << s.message;
    for (const auto& e : s.parameters) {
      const double v = get_param(truth, e.id);
      c.boot += e.boot_low <= v && v <= e.boot_high;
      c.gn += e.identifiable && e.ci_low <= v && v <= e.ci_high;
      ++c.total;
    }
    if (validation_gap) {
      // Held-out: the next flight of the same vehicle.
      SyntheticOptions vo;
      make(unsigned(r + 1000), &vo);
      const FlightLog held = synthetic_log(truth, vo);
      ModelTerms true_terms;
      true_terms.delay = vo.delay;  // the truth as it is: its delay included
      const ValidationResult v =
          validate_prediction(held, {}, 0.05, {{"truth", truth, true_terms}, {"fitted", s.fitted, s.fitted_terms}});
      validation_gap->push_back(v.errors[2].rms(0) / v.errors[1].rms(0) - 1.0);
    }
  }
  return c;
}

const SyntheticOptions& exact_model(unsigned seed, SyntheticOptions* so) {
  *so = noisy_flight(seed);
  return *so;
}

/// The same flights through a plant whose rotors get the command 6 ms late:
/// a delay the fit (no delay term free) cannot represent.
const SyntheticOptions& delayed_plant(unsigned seed, SyntheticOptions* so) {
  *so = noisy_flight(seed);
  so->delay = 0.006;
  so->substeps = 2;
  return *so;
}

TEST(IdentifyUncertainty, BlockBootstrapCoversTheTruthUnderColouredAndProcessNoise) {
  const Coverage c = coverage_over(40, exact_model);
  const double boot = double(c.boot) / c.total, gn = double(c.gn) / c.total;
  std::printf("40 synthetic flights, coloured noise (rho 0.8) and torque disturbances (1e-4 N m, 20 ms): 95 %% "
              "intervals cover the truth: bootstrap %d of %d = %.3f, Gauss-Newton %d of %d = %.3f\n",
              c.boot, c.total, boot, c.gn, c.total, gn);
  EXPECT_GE(boot, 0.90);
  EXPECT_LT(gn, boot) << "the Gauss-Newton intervals assume white residuals; here they cannot cover as well";
}

TEST(IdentifyUncertainty, AModelErrorTheFitCannotRepresentIsReportedNotAsserted) {
  std::vector<double> gap;
  const Coverage c = coverage_over(12, delayed_plant, &gap);
  double mean_gap = 0.0;
  for (double g : gap) mean_gap += g / double(gap.size());
  std::printf("with an unmodelled 6 ms command delay, 12 flights: bootstrap coverage %d of %d = %.3f, Gauss-Newton "
              "%d of %d = %.3f; held-out roll-rate prediction RMS of the fitted set %+.1f %% against the truth's\n",
              c.boot, c.total, double(c.boot) / c.total, c.gn, c.total, double(c.gn) / c.total, 100.0 * mean_gap);
  EXPECT_EQ(c.total, 12 * 8);
}

TEST(IdentifyUncertainty, FittedSetPredictsHeldOutDataAsTheTruthDoesAndBeatsHoldAndAWrongSet) {
  const QuadParams truth = synthetic_truth();
  SyntheticOptions so = noisy_flight(1);
  so.torque_noise = 0.0;
  so.noise_rho = 0.0;
  const FlightLog fit_log = synthetic_log(truth, so);
  const IdentificationSummary s = identify(fit_log, synthetic_options(truth));
  ASSERT_TRUE(s.ok) << s.message;
  SyntheticOptions vo = so;
  vo.seed = 777;
  const FlightLog held = synthetic_log(truth, vo);
  QuadParams wrong = truth;
  wrong.Jxx *= 1.5;
  wrong.actuator.motor_lag *= 0.5;
  const ValidationResult v =
      validate_prediction(held, {}, 0.05, {{"truth", truth, {}}, {"fitted", s.fitted, s.fitted_terms}, {"wrong", wrong, {}}});
  std::printf("%s\n", v.brief().c_str());
  ASSERT_EQ(v.errors.size(), 4u);
  EXPECT_EQ(v.errors[0].name, "hold");
  for (int a = 0; a < 4; ++a) {
    const double hold = v.errors[0].rms(a), tru = v.errors[1].rms(a), fit = v.errors[2].rms(a), bad = v.errors[3].rms(a);
    // The truth's error is the measurement noise: √2 σ for the rates (the
    // horizon starts from a noisy measured rate), σ for the specific force
    // (predicted from the actuator state); the fitted set's lies within 1 % of it.
    EXPECT_NEAR(fit, tru, 0.01 * tru) << "signal " << a;
    EXPECT_NEAR(tru, a < 3 ? 0.02 * std::sqrt(2.0) : 0.3, 0.05 * tru) << "signal " << a;
    if (a < 3) {
      EXPECT_LT(fit, hold) << "signal " << a;
    }
    if (a == 0 || a == 3) {
      EXPECT_LT(fit, bad) << "signal " << a;
    }
  }
}

}  // namespace
}  // namespace qcd::design

namespace qcd::design {
namespace {

/// A 10-s flight under the rate controller with Gauss–Markov torque
/// disturbances of σ 1e-4 N·m (50 ms): hover-like for small reference amplitudes.
FlightLog closed_loop_flight(double amplitude, unsigned seed, double duration = 10.0) {
  SyntheticOptions so;
  so.seed = seed;
  so.duration = duration;
  so.gaps = {};
  so.cutoffs = {};
  so.sigma_gyro = 0.02;
  so.sigma_acc = 0.3;
  so.noise_rho = 0.8;
  so.torque_noise = 1.0e-4;
  so.torque_noise_time = 0.05;
  so.roll_pitch_rate = amplitude;
  so.yaw_rate = amplitude;
  return synthetic_log(synthetic_truth(), so);
}

bool warned(const IdentificationSummary& s, const std::string& name) {
  for (const auto& w : s.warnings)
    if (w.rfind(name + " ", 0) == 0) return true;
  return false;
}

TEST(IdentifyExcitation, ClosedLoopHoverBiasIsFlaggedWheneverTheInertiaErrorExceedsTenPercent) {
  const QuadParams truth = synthetic_truth();
  int flagged_large = 0, quiet_small = 0;
  for (double amplitude : {0.1, 0.3, 0.6, 1.0, 2.0, 4.0}) {
    IdentificationOptions o = synthetic_options(truth);
    o.max_iterations = 40;
    o.noise_from_residuals = true;
    const IdentificationSummary s = identify(closed_loop_flight(amplitude, 77), o);
    ASSERT_TRUE(s.ok) << s.message;
    for (const auto& e : s.parameters) {
      if (e.id != IdentParam::Jxx && e.id != IdentParam::Jyy) continue;
      const double error = e.value / get_param(truth, e.id) - 1.0;
      const bool flag = warned(s, e.name);
      const int axis = e.id == IdentParam::Jxx ? 0 : 1;
      std::printf("reference amplitude %.1f rad/s: %s error %+.1f %%, unexplained/rotor torque %.2f, %s\n", amplitude,
                  e.name.c_str(), 100.0 * error, s.excitation[0].ratio(axis), flag ? "FLAGGED" : "not flagged");
      if (std::abs(error) > 0.10) {
        EXPECT_TRUE(flag) << e.name << " is " << 100.0 * error << " % off and not flagged";
        flagged_large += flag;
      }
      if (!flag) quiet_small += std::abs(error) <= 0.10;
    }
  }
  EXPECT_GT(flagged_large, 0) << "the sweep must reach fits the closed loop biases by more than 10 %";
  EXPECT_GT(quiet_small, 0) << "and fits the diagnostic rightly leaves alone";
}

TEST(IdentifyExcitation, JointWithAnExcitationLogTheInertiasComeWithinTwoPercent) {
  const QuadParams truth = synthetic_truth();
  IdentificationOptions o = synthetic_options(truth);
  o.max_iterations = 40;
  o.noise_from_residuals = true;
  const IdentificationSummary hover = identify(closed_loop_flight(0.1, 78), o);
  const IdentificationSummary joint = identify({{"hover", closed_loop_flight(0.1, 78), {}}, {"excitation", closed_loop_flight(4.0, 79, 30.0), {}}}, o);
  ASSERT_TRUE(hover.ok && joint.ok) << joint.message;
  for (std::size_t i = 0; i < joint.parameters.size(); ++i) {
    const auto& e = joint.parameters[i];
    if (e.id != IdentParam::Jxx && e.id != IdentParam::Jyy) continue;
    const double v = get_param(truth, e.id);
    std::printf("%s: hover alone %+.1f %%, joint %+.2f %% (bootstrap-free GN std %.2f %%, share of the excitation "
                "log %.2f)\n",
                e.name.c_str(), 100.0 * (hover.parameters[i].value / v - 1.0), 100.0 * (e.value / v - 1.0),
                100.0 * e.std / v, joint.information_share[i][1]);
    EXPECT_GT(std::abs(hover.parameters[i].value / v - 1.0), 0.10) << "the hover log alone must be biased for this to test anything";
    EXPECT_NEAR(e.value, v, 0.02 * v) << e.name;
    EXPECT_FALSE(warned(joint, e.name));
  }
}

}  // namespace
}  // namespace qcd::design
