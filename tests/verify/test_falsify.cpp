// Falsification (verify/falsify.hpp) against closed forms, a dense grid, and
// central differences of its own smooth robustness.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/params.hpp"
#include "verify/falsify.hpp"

namespace qcd::verify {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

DisturbanceOptions quiet() {
  DisturbanceOptions d;
  d.aero_amplitude = d.sensor_amplitude = d.external_scale = 0.0;
  return d;
}

/// SMC-BS with a tanh boundary layer on the seed plant: smooth in its parameters.
FalsifyScenario smooth_scenario(double duration) {
  FalsifyScenario s;
  s.plant = paper_params();
  s.controller = seed_controller_config(ControllerType::smc_bs);
  s.controller.switching = Switching::tanh;
  s.controller.boundary_layer = 1.0;
  s.trajectory = StepTrajectory(Vec3<double>(0, 0, 0), Vec3<double>(0, 0, 1), 0.0);
  s.disturbances = quiet();
  s.sim.duration = duration;
  s.sim.dt_ctrl = 1e-3;
  return s;
}

NamedRequirement requirement(const std::string& name, const std::string& text) {
  NamedRequirement q;
  q.name = name;
  FormulaError e;
  EXPECT_TRUE(Requirement::parse(text, run_signal_names(false), &q.formula, &e)) << text << ": " << e.message;
  return q;
}

SearchDimension parameter(Param p, double lo, double hi) {
  SearchDimension d;
  d.param = p;
  d.lower = lo;
  d.upper = hi;
  return d;
}

SearchDimension offset(int state, double lo, double hi) {
  SearchDimension d;
  d.kind = SearchDimension::Kind::initial_offset;
  d.state = state;
  d.lower = lo;
  d.upper = hi;
  return d;
}

TEST(Falsify, SmoothRobustnessGradientMatchesCentralDifferences) {
  FalsifyOptions o;
  o.scenario = smooth_scenario(3.0);
  o.scenario.disturbances.external_scale = 0.1;
  o.scenario.disturbances.aero_amplitude = 0.5;
  // A gust from t = 0.5 s with a moment term, so the wind's drag and moment both enter.
  GustOptions& gust = o.scenario.disturbances.gust;
  gust.enabled = true;
  gust.start = 0.5;
  gust.ramp = 1.0;
  gust.moment = 0.02;
  gust.direction = Vec3<double>(1.0, 0.0, 0.5);
  o.requirements = {requirement("overshoot", "always[0, 3] (z <= 1.3)")};
  o.space = {parameter(Param::m, 0.9, 1.35),   parameter(Param::T_m, 0.0, 0.03), parameter(Param::s_en, 0.0, 0.3),
             parameter(Param::A_ae, 0.0, 1.0), offset(kZ, -0.1, 0.1),          parameter(Param::wind, 0.0, 5.0),
             parameter(Param::ext_phase, 0.0, 2 * M_PI), parameter(Param::aero_phase, 0.0, 2 * M_PI)};
  o.temperature = 1e-2;
  const std::vector<double> x = {1.2, 0.012, 0.2, 0.5, 0.03, 2.5, 1.3, 4.0};
  double value = 0.0, exact = 0.0;
  std::vector<double> grad;
  ASSERT_TRUE(smooth_robustness_at(o, 0, x, &value, &grad, &exact));
  // The Jet run's values are the double run's (up to the rounding of the
  // disturbance terms, which the Jet run adds in another order).
  const FalsifyPoint p = evaluate_at(o, x);
  EXPECT_NEAR(exact, p.robustness[0], 1e-9);
  // Soft max over n samples: within τ·log n of the exact value, and above it
  // (a max: the soft max of `always`'s min of c − z is below the min).
  EXPECT_LE(value, exact + 1e-12);
  EXPECT_GE(value, exact - o.temperature * std::log(3001.0) - 1e-12);
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double h = 1e-5 * (o.space[k].upper - o.space[k].lower);
    std::vector<double> xp = x, xm = x, g;
    xp[k] += h;
    xm[k] -= h;
    double fp = 0.0, fm = 0.0;
    ASSERT_TRUE(smooth_robustness_at(o, 0, xp, &fp, &g));
    ASSERT_TRUE(smooth_robustness_at(o, 0, xm, &fm, &g));
    const double fd = (fp - fm) / (2 * h);
    EXPECT_NEAR(grad[k], fd, 1e-5 * (1.0 + std::abs(fd))) << o.space[k].name();
    std::printf("d rho / d %s: Jet %.10g, central difference %.10g\n", o.space[k].name().c_str(), grad[k], fd);
  }
}

TEST(Falsify, FindsTheWorstCornerOfAMonotoneRobustness) {
  // ρ = 0.5 − x(0) = 0.5 − offset: smallest at the offset's upper end, 0.2;
  // the mass does not enter it.
  FalsifyOptions o;
  o.scenario = smooth_scenario(0.05);
  o.requirements = {requirement("start", "always[0, 0] (x <= 0.5)")};
  o.space = {offset(kX, -0.2, 0.3), parameter(Param::m, 1.0, 1.2)};
  o.screen = 8;
  o.starts = 1;
  o.iterations = 20;
  const FalsifySummary s = falsify(o);
  ASSERT_EQ(s.termination, Termination::completed) << s.message;
  const RequirementOutcome& q = s.requirements[0];
  EXPECT_NEAR(q.worst, 0.2, 1e-3);
  EXPECT_GE(q.worst, 0.2 - 1e-12);  // nothing below the true minimum
  EXPECT_LT(q.worst, q.screen_best);  // the descent, not the screen, got there
  EXPECT_FALSE(q.counterexample);
}

TEST(Falsify, FindsAnInteriorMinimum) {
  // ρ = (x(0) − 0.1)² + 1: smallest, 1, at the interior offset 0.1.
  FalsifyOptions o;
  o.scenario = smooth_scenario(0.05);
  o.requirements = {requirement("bowl", "always[0, 0] ((x - 0.1) * (x - 0.1) + 1 >= 0)")};
  o.space = {offset(kX, -0.3, 0.4)};
  o.screen = 4;
  o.starts = 1;
  o.iterations = 30;
  const FalsifySummary s = falsify(o);
  const RequirementOutcome& q = s.requirements[0];
  EXPECT_NEAR(q.worst, 1.0, 1e-6);
  EXPECT_NEAR(s.points[q.point].x[0], 0.1, 1e-3);
}

TEST(Falsify, ReachesADenseGridsMinimumOverMass) {
  // Overshoot of a z step against the plant's mass (the controller keeps the
  // nominal 1.12 kg): the search must do at least as well as a 46-point grid.
  FalsifyOptions o;
  o.scenario = smooth_scenario(4.0);
  o.requirements = {requirement("overshoot", "always (z <= 1.2)")};
  o.space = {parameter(Param::m, 0.9, 1.35)};
  o.screen = 6;
  o.starts = 2;
  o.iterations = 15;
  double grid_min = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 45; ++i)
    grid_min = std::min(grid_min, evaluate_at(o, {0.9 + 0.01 * i}).robustness[0]);
  const FalsifySummary s = falsify(o);
  std::printf("grid minimum %.10g, search %.10g in %ld simulations\n", grid_min, s.requirements[0].worst, s.simulations);
  EXPECT_LE(s.requirements[0].worst, grid_min + 1e-3);
  EXPECT_LT(s.simulations, 46);
}

TEST(Falsify, SameBitsForAnyThreadCountAndRun) {
  FalsifyOptions o;
  o.scenario = smooth_scenario(2.0);
  o.scenario.disturbances.external_scale = 0.1;
  o.requirements = {requirement("overshoot", "always (z <= 1.1)"), requirement("tilt", "always (tilt <= 10 deg)")};
  o.space = {parameter(Param::m, 0.9, 1.35), parameter(Param::s_en, 0.0, 0.5)};
  o.screen = 6;
  o.starts = 1;
  o.iterations = 4;
  o.threads = 1;
  const FalsifySummary a = falsify(o);
  o.threads = 2;
  const FalsifySummary b = falsify(o);
  const FalsifySummary c = falsify(o);
  for (const FalsifySummary* other : {&b, &c}) {
    ASSERT_EQ(a.points.size(), other->points.size());
    for (std::size_t i = 0; i < a.points.size(); ++i) {
      EXPECT_EQ(a.points[i].x, other->points[i].x);
      EXPECT_EQ(a.points[i].robustness, other->points[i].robustness);
    }
  }
}

TEST(Falsify, FliesOnlyVehiclesThatCanExist) {
  // Inertias ±10 % and Jzz up to 1.2× the seed's (0.0119, 0.0119, 0.0223):
  // 44 % of the box has Jxx + Jyy < Jzz, which no rigid body has.
  FalsifyOptions o;
  o.scenario = smooth_scenario(0.5);
  const QuadParams& p = o.scenario.plant;
  o.requirements = {requirement("overshoot", "always (z <= 1.2)")};
  o.space = {parameter(Param::Jxx, 0.9 * p.Jxx, 1.1 * p.Jxx), parameter(Param::Jyy, 0.9 * p.Jyy, 1.1 * p.Jyy),
             parameter(Param::Jzz, 0.9 * p.Jzz, 1.2 * p.Jzz)};
  o.screen = 24;
  o.starts = 1;
  o.iterations = 3;
  const FalsifySummary s = falsify(o);
  EXPECT_GT(s.skipped_unphysical, 3);   // of 25: the centre and 24 Sobol points
  EXPECT_LT(s.skipped_unphysical, 20);
  for (const FalsifyPoint& q : s.points) EXPECT_GE(q.x[0] + q.x[1] * (1 + 1e-9), q.x[2]);
}

// SPEC §11's envelope over X × U measures the inputs as commanded too: with
// a 20 ms motor lag the applied inputs lag the controller's commands, so
// some command reaches past the applied input's extreme. A U with that end
// between the two extremes (the other far off) is left by the command only:
// the robustness of always (envelope >= 0) is negative and equals the
// smallest half-width-scaled distance to U's sides of the recorded columns
// u_i and u_i_cmd, computed here, while the applied column alone stays in U.
TEST(Falsify, EnvelopeIsLeftByACommandOutsideUWhileTheAppliedInputStaysIn) {
  FalsifyOptions o;
  o.scenario = smooth_scenario(2.0);
  o.scenario.trajectory = StepTrajectory(Vec3<double>(0, 0, 0), Vec3<double>(1, 1, 1), 0.0);
  o.scenario.plant.actuator.motor_lag = 0.02;
  ensure_envelope_requirement(&o.requirements);
  StateEnvelope unconstrained;  // every range lower == upper: nothing constrained
  o.envelope = unconstrained;
  ClosedLoopRecord rec;
  ASSERT_EQ(record_at(o, {}, &rec).status, SimStatus::ok);
  ASSERT_GT(rec.size(), 100u);
  // The input and side where the command reaches furthest past the applied input.
  int input = -1, side = 0;
  double gap = 0.0;
  double applied_end = 0.0, command_end = 0.0, far_end = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int sgn : {1, -1}) {
      double a = -kInf, c = -kInf, other = kInf;
      for (std::size_t k = 0; k < rec.size(); ++k) {
        a = std::max(a, sgn * rec.inputs[k](i));
        c = std::max(c, sgn * rec.command[k](i));
        other = std::min({other, sgn * rec.inputs[k](i), sgn * rec.command[k](i)});
      }
      if (c - a > gap) {
        gap = c - a;
        input = i;
        side = sgn;
        applied_end = a;
        command_end = c;
        far_end = other;
      }
    }
  ASSERT_GE(input, 0) << "no command reaches past its applied input";
  ASSERT_GT(gap, 1e-3);
  // In the sign-flipped coordinate: U's near end between the extremes, its far end 1 below everything.
  const double near = 0.5 * (applied_end + command_end), far = far_end - 1.0;
  const double lo = side > 0 ? far : -near, hi = side > 0 ? near : -far;
  o.envelope->input_lower[std::size_t(input)] = lo;
  o.envelope->input_upper[std::size_t(input)] = hi;
  const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  double applied_only = kInf, both = kInf;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    const double a = (half - std::abs(rec.inputs[k](input) - mid)) / half;
    const double c = (half - std::abs(rec.command[k](input) - mid)) / half;
    applied_only = std::min(applied_only, a);
    both = std::min({both, a, c});
  }
  EXPECT_GT(applied_only, 0.0) << kInputNames[std::size_t(input)] << ": the applied input stays in U";
  EXPECT_LT(both, 0.0);
  const FalsifyPoint p = evaluate_at(o, {});
  ASSERT_EQ(p.robustness.size(), 1u);
  EXPECT_LT(p.robustness[0], 0.0);
  EXPECT_NEAR(p.robustness[0], both, 1e-12);
  std::printf("%s: U = [%.6g, %.6g], applied-only distance %.6g, with the command %.6g, robustness %.6g\n",
              std::string(kInputNames[std::size_t(input)]).c_str(), lo, hi, applied_only, both, p.robustness[0]);
}

TEST(Falsify, InvalidOptionsAreReportedNotThrown) {
  FalsifyOptions o;
  o.scenario = smooth_scenario(1.0);
  o.space = {parameter(Param::m, 1.2, 1.0), parameter(Param::wind, 0.0, 3.0), parameter(Param::Jzz, 0.5, 0.6)};
  const FalsifySummary s = falsify(o);
  EXPECT_EQ(s.termination, Termination::invalid_options);
  EXPECT_NE(s.message.find("requirements: none"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("m: empty range"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("wind: the scenario has no gust"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("holds no physical vehicle"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace qcd::verify
