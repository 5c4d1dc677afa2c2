// The design loop's requirement penalties (loop/requirement_penalties.hpp):
// which formulas are recognised as settle(…), the band each scenario gets
// from its own step, and the synthesis cost they add — checked against the
// hinge sum ½·w·Σ (Δ/T)·max(0, |e| − target)²/band² computed here from a
// separate closed-loop run of the same scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "core/run_signals.hpp"
#include "loop/requirement_penalties.hpp"

namespace qcd::loop {
namespace {

Requirement parse(const std::string& text) {
  Requirement r;
  FormulaError e;
  EXPECT_TRUE(Requirement::parse(text, run_signal_names(true), &r, &e)) << text << ": " << e.message;
  return r;
}

TEST(SettleRequirement, RecognisesSettleAndNothingElse) {
  const auto x = settle_requirement(parse("settle(x, 2 %, 8 s)"));
  ASSERT_TRUE(x.has_value());
  EXPECT_EQ(x->channel, kChX);
  EXPECT_DOUBLE_EQ(x->tol, 0.02);
  EXPECT_DOUBLE_EQ(x->by, 8.0);
  const auto z = settle_requirement(parse("settle(z, 0.05, 3)"));
  ASSERT_TRUE(z.has_value());
  EXPECT_EQ(z->channel, kChZ);
  EXPECT_DOUBLE_EQ(z->tol, 0.05);
  EXPECT_DOUBLE_EQ(z->by, 3.0);
  // Formulas of other shapes, even ones that look alike, are not settles.
  EXPECT_FALSE(settle_requirement(parse("always (tilt <= 35 deg)")).has_value());
  EXPECT_FALSE(settle_requirement(parse("eventually[0, 8] always (|x - 1| <= 0.02)")).has_value());
  EXPECT_FALSE(settle_requirement(parse("settle(x, 2 %, 8 s) and settle(y, 2 %, 8 s)")).has_value());
}

std::vector<verify::NamedRequirement> three_settles() {
  return {{"settle_x", parse("settle(x, 2 %, 8 s)")},
          {"settle_z", parse("settle(z, 5 %, 3 s)")},
          {"tilt", parse("always (tilt <= 35 deg)")}};
}

TEST(SettlePenalties, BandFromTheScenariosOwnStep) {
  design::DesignScenario s;
  s.trajectory = StepTrajectory(Vec3<double>(0, 0, 0), Vec3<double>(1.0, 0.0, 2.0), 0.0);
  s.x0(kX) = 0.25;  // the step is measured from where the run starts: |1 − 0.25|
  const auto p = settle_penalties(three_settles(), s, 0.5);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].channel, kChX);
  EXPECT_DOUBLE_EQ(p[0].band, 0.02 * 0.75);
  EXPECT_DOUBLE_EQ(p[0].target, 0.5 * 0.02 * 0.75);
  EXPECT_DOUBLE_EQ(p[0].after, 8.0);
  EXPECT_EQ(p[1].channel, kChZ);
  EXPECT_DOUBLE_EQ(p[1].band, 0.05 * 2.0);
  EXPECT_DOUBLE_EQ(p[1].after, 3.0);
  // No step on y: settle(y) would get no band; a helix gets no penalty at all.
  const std::vector<verify::NamedRequirement> y{{"settle_y", parse("settle(y, 2 %, 8 s)")}};
  EXPECT_TRUE(settle_penalties(y, s, 0.5).empty());
  design::DesignScenario h;
  h.trajectory = HelixTrajectory();
  EXPECT_TRUE(settle_penalties(three_settles(), h, 0.5).empty());
}

TEST(SettlePenalties, SynthesisCostAddsTheHingeSum) {
  ControllerConfig<double> c = seed_controller_config(ControllerType::pfoid_smc_bs);
  c.switching = Switching::tanh;
  c.boundary_layer = 1.0;
  design::SynthesisOptions o;
  o.space.initial = c;
  for (auto& ch : o.space.gains)
    for (auto& b : ch) b = {false, 0.0, 1e3};
  o.space.gains[kChZ][std::size_t(design::Gain::k)] = {true, 1.0, 100.0};  // one free gain; the cost is taken at the start
  o.space.enforce_stability = false;
  o.max_iterations = 0;
  o.check_gradient = false;
  o.num_threads = 1;
  o.samples = 300;
  design::DesignScenario s;
  s.name = "z step";
  s.plant = paper_params();
  s.trajectory = StepTrajectory(Vec3<double>(0, 0, 0), Vec3<double>(0, 0, 1), 0.0);
  s.disturbances.aero_amplitude = s.disturbances.sensor_amplitude = s.disturbances.external_scale = 0.0;
  s.sim.duration = 2.0;
  s.sim.dt_ctrl = 1e-3;
  design::SettlePenalty pen;
  pen.channel = kChZ;
  pen.band = 0.02;
  pen.target = 0.01;
  pen.after = 1.0;
  s.settle = {pen};
  o.scenarios = {s};
  const double w = 7.0;
  o.weights.requirements = 0.0;
  const design::SynthesisSummary off = design::synthesize(o);
  o.weights.requirements = w;
  const design::SynthesisSummary on = design::synthesize(o);
  ASSERT_TRUE(std::isfinite(off.initial_cost));
  ASSERT_TRUE(std::isfinite(on.initial_cost));

  // The same run, as the synthesis flies it (smooth limits, its SOE
  // tolerance), sampled as the residuals are: every stride-th control
  // instant after t = 0, `samples` of them.
  ControllerConfig<double> dc = c;
  dc.smooth_limits = true;
  dc.fractional.tolerance = std::max(dc.fractional.tolerance, o.fractional_tolerance);
  DisturbanceModel<double> dist(s.disturbances, s.plant);
  std::vector<double> t, e;
  const auto reference = [&](double tt) { return to_flight_reference<double>(qcd::evaluate(s.trajectory, tt)); };
  run_closed_loop(s.plant, dc, reference, dist, s.sim, Vec12<double>(Vec12<double>::Zero()), [&](const ClosedLoopView<double>& v) {
    t.push_back(v.step.t);
    e.push_back(v.channels[kChZ].err);
  });
  const long steps = s.sim.steps();
  const long stride = std::max<long>(1, steps / o.samples);
  const long samples = steps / stride;
  double sum = 0.0;
  long taken = 0, penalised = 0;
  for (std::size_t k = 1; k < t.size() && taken < samples; ++k) {
    if (long(k) % stride != 0) continue;
    ++taken;
    const double excess = std::abs(e[k]) - pen.target;
    if (t[k] >= pen.after && excess > 0.0) {
      sum += excess * excess;
      ++penalised;
    }
  }
  ASSERT_EQ(taken, samples);
  ASSERT_GT(penalised, 10);  // the z step is still outside the target after 1 s
  const double expected = 0.5 * w * double(stride) * s.sim.dt_ctrl / s.sim.duration * sum / (pen.band * pen.band);
  EXPECT_NEAR(on.initial_cost - off.initial_cost, expected, 1e-9 * expected);
}

}  // namespace
}  // namespace qcd::loop
