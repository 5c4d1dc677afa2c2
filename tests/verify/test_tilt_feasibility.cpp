// SPEC §8's tilt feasibility (verify/tilt_feasibility.hpp) against its
// closed form: at the nominal vehicle with only the external term, d⁺_x =
// d⁺_y = 22·s_en (18 + 4cos(πt/6) at t = 0), and with φ, θ within ±35° and
// u_z ≥ m̂g the smallest thrust acceleration is g·cos²35°, so
// a_max = g·cos²35°·tan 35° and the largest feasible scale s_en* = a_max/22.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "verify/tilt_feasibility.hpp"

namespace qcd::verify {
namespace {

const double kTilt = 35.0 * std::numbers::pi / 180.0;

TiltFeasibilityOptions options(double s_en) {
  TiltFeasibilityOptions o;
  o.envelope = BoundProblem::with_nominal(paper_params(), 15.0);
  o.envelope.set(kVarAAe, 0.0, 0.0);
  o.envelope.set(kVarSEn, s_en, s_en);
  for (int s : {kPhi, kTheta}) o.envelope.set(BoundVar(state_var(s)), -kTilt, kTilt);
  const double mg = paper_params().m * paper_params().g;
  o.envelope.set(BoundVar(input_var(kUz)), mg, 2.0 * mg);
  o.max_tilt = kTilt;
  o.margin = 0.05;
  o.bound.ipopt_starts = 2;
  o.s_en_tolerance = 1e-4;
  return o;
}

double a_max_closed_form() {
  return paper_params().g * std::cos(kTilt) * std::cos(kTilt) * std::tan(kTilt);
}

TEST(TiltFeasibility, SmallestThrustAccelerationAndLimitMatchTheClosedForm) {
  const TiltFeasibility r = tilt_feasibility(options(0.1));
  ASSERT_TRUE(r.is_valid()) << r.message;
  EXPECT_NEAR(r.a_g_min, paper_params().g * std::cos(kTilt) * std::cos(kTilt), 1e-12);
  EXPECT_NEAR(r.a_max, a_max_closed_form(), 1e-12);
  EXPECT_NEAR(r.a_max, paper_params().g / 2.0 * std::sin(70.0 * std::numbers::pi / 180.0), 1e-12);
  for (const TiltAxis* a : {&r.x, &r.y}) {
    EXPECT_LE(a->dplus_lower, 2.2 + 1e-9);
    EXPECT_GE(a->dplus_upper, 2.2 - 1e-9);
    EXPECT_LE(a->dplus_upper - a->dplus_lower, 1e-3 * 2.2);
    EXPECT_TRUE(a->necessary);
    EXPECT_TRUE(a->gain_room);
  }
  EXPECT_TRUE(r.feasible());
  EXPECT_TRUE(r.binding.empty()) << r.binding;
  // s_en* = a_max/22 from below, within the tolerance and the bound's gap.
  const double limit = a_max_closed_form() / 22.0;
  EXPECT_LE(r.s_en_limit, limit + 1e-9);
  EXPECT_GE(r.s_en_limit, limit * (1.0 - 2e-3) - 1e-4);
}

TEST(TiltFeasibility, ADisturbanceAboveTheLimitNamesWhatBinds) {
  const TiltFeasibility r = tilt_feasibility(options(0.5));
  ASSERT_TRUE(r.is_valid()) << r.message;
  EXPECT_FALSE(r.x.necessary);
  EXPECT_TRUE(r.x.violated);  // d⁺_x = 11 is attained: no gains can hold
  EXPECT_FALSE(r.feasible());
  char expected[128];
  std::snprintf(expected, sizeof expected, "d⁺_x = 11 > a_max = %.3g: no gains can hold at s_en = 0.5", a_max_closed_form());
  EXPECT_NE(r.binding.find(expected), std::string::npos) << r.binding;
  std::snprintf(expected, sizeof expected, "holds up to s_en = %.3g", r.s_en_limit);
  EXPECT_NE(r.binding.find(expected), std::string::npos) << r.binding;
  EXPECT_NEAR(r.s_en_limit, a_max_closed_form() / 22.0, 2e-3 * a_max_closed_form() / 22.0 + 1e-4);
}

TEST(TiltFeasibility, TheMarginCanLeaveNoRoomForTheSwitchingGain) {
  // 22·0.205 = 4.51 < a_max = 4.61, but (1 + 0.05)·4.51 = 4.74 > a_max.
  TiltFeasibilityOptions o = options(0.205);
  o.find_s_en_limit = false;
  const TiltFeasibility r = tilt_feasibility(o);
  ASSERT_TRUE(r.is_valid()) << r.message;
  EXPECT_TRUE(r.x.necessary);
  EXPECT_FALSE(r.x.gain_room);
  EXPECT_NEAR(r.x.k_min, 1.05 * 22 * 0.205, 1e-2);
  EXPECT_TRUE(std::isnan(r.s_en_limit));
  EXPECT_NE(r.binding.find("does not fit under the tilt limit"), std::string::npos) << r.binding;
}

TEST(TiltFeasibility, InvalidOptionsAreReported) {
  TiltFeasibilityOptions o = options(0.1);
  o.max_tilt = 2.0;
  const TiltFeasibility r = tilt_feasibility(o);
  EXPECT_FALSE(r.is_valid());
  EXPECT_NE(r.message.find("max_tilt"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace qcd::verify
