// Numerical guards of the singular configurations (issue 9): each gives a
// named result and a finite, closed-form value instead of NaN or infinity.
//  - cos θ → 0 in the position loop: uz = m·a_g/0.3, flag tilt_compensation_capped;
//  - uz → 0 (az + g ≤ 0.1 g): a_g = 0.1 g, flag thrust_floor;
//  - a zero-width or zero-containing interval divisor: an unbounded enclosure
//    (is_unbounded, divisor_contains_zero), never NaN ends.
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/controllers/position_loop.hpp"
#include "core/params.hpp"
#include "verify/dual.hpp"
#include "verify/interval.hpp"

namespace qcd {
namespace {

using verify::divisor_contains_zero;
using verify::Interval;
using verify::is_unbounded;

constexpr double kHalfPi = std::numbers::pi / 2.0;
constexpr double kMaxTilt = 35.0 * std::numbers::pi / 180.0;

bool finite(const AttitudeCommand<double>& a) {
  return std::isfinite(a.phi_d) && std::isfinite(a.theta_d) && std::isfinite(a.uz);
}

// ---------------------------------------------------------------- cos θ → 0

TEST(Guards, PositionLoopAtThetaHalfPiCapsTheTiltCompensation) {
  const QuadParams p = paper_params();
  // θ = π/2 (cos θ = 6.1e-17): uz = m·g/0.3, not m·g/cos θ ≈ 1.8e17 N.
  const AttitudeCommand<double> a = position_loop(0.0, 0.0, 0.0, 0.0, 0.0, kHalfPi, p.m, p.g, kMaxTilt);
  ASSERT_TRUE(finite(a));
  EXPECT_TRUE(a.tilt_compensation_capped);
  EXPECT_FALSE(a.thrust_floor);
  EXPECT_DOUBLE_EQ(a.uz, p.m * p.g / 0.3);
  EXPECT_EQ(a.phi_d, 0.0);
  EXPECT_EQ(a.theta_d, 0.0);
  // Beyond π/2 (cos θ < 0) and with φ at −π/2 as well: still the cap, not a negative thrust.
  const AttitudeCommand<double> b = position_loop(0.0, 0.0, 0.0, 0.0, -kHalfPi, 2.0, p.m, p.g, kMaxTilt);
  EXPECT_TRUE(b.tilt_compensation_capped);
  EXPECT_DOUBLE_EQ(b.uz, p.m * p.g / 0.3);
}

TEST(Guards, PositionLoopJustInsideTheCapDividesByTheCosine) {
  const QuadParams p = paper_params();
  const double theta = std::acos(0.31);  // cφ cθ = 0.31 > 0.3
  const AttitudeCommand<double> a = position_loop(0.0, 0.0, 1.0, 0.0, 0.0, theta, p.m, p.g, kMaxTilt);
  EXPECT_FALSE(a.tilt_compensation_capped);
  EXPECT_NEAR(a.uz, p.m * (1.0 + p.g) / 0.31, 1e-12 * a.uz);
}

TEST(Guards, PositionLoopDerivativesAtTheCapAreFiniteAndExact) {
  // Automatic differentiation through the guard (synthesis runs use Jets):
  // at the cap uz = m·(az + g)/0.3, so ∂uz/∂θ = 0, ∂uz/∂m = (az + g)/0.3, ∂uz/∂az = m/0.3.
  using J = ceres::Jet<double, 3>;
  const QuadParams p = paper_params();
  const double az = 0.7;
  const J theta(kHalfPi, 0), mass(p.m, 1), a_z(az, 2);
  const AttitudeCommand<J> a = position_loop(J(0.0), J(0.0), a_z, J(0.0), J(0.0), theta, mass, J(p.g), kMaxTilt);
  EXPECT_TRUE(a.tilt_compensation_capped);
  EXPECT_DOUBLE_EQ(a.uz.a, p.m * (az + p.g) / 0.3);
  EXPECT_EQ(a.uz.v(0), 0.0);
  EXPECT_DOUBLE_EQ(a.uz.v(1), (az + p.g) / 0.3);
  EXPECT_DOUBLE_EQ(a.uz.v(2), p.m / 0.3);
}

// ---------------------------------------------------------------- uz → 0

TEST(Guards, PositionLoopFreeFallCommandKeepsThrustAtTheFloor) {
  const QuadParams p = paper_params();
  // az = −2g asks for negative thrust; a_g = 0.1 g: uz = 0.1·m·g, θd = atan2(ax, 0.1 g).
  const double ax = 0.5;
  const AttitudeCommand<double> a = position_loop(ax, 0.0, -2.0 * p.g, 0.0, 0.0, 0.0, p.m, p.g, kMaxTilt);
  ASSERT_TRUE(finite(a));
  EXPECT_TRUE(a.thrust_floor);
  EXPECT_FALSE(a.tilt_compensation_capped);
  EXPECT_DOUBLE_EQ(a.uz, p.m * (0.1 * p.g));
  EXPECT_DOUBLE_EQ(a.theta_d, std::atan2(ax, 0.1 * p.g));
  EXPECT_EQ(a.phi_d, 0.0);
  EXPECT_FALSE(a.tilt_limited);  // atan2(0.5, 0.981) = 27.0° < 35°
  // az = −g exactly (uz would be 0) and az = −∞: the same floor.
  for (double z : {-p.g, -std::numeric_limits<double>::infinity()}) {
    const AttitudeCommand<double> b = position_loop(0.0, 0.0, z, 0.0, 0.0, 0.0, p.m, p.g, kMaxTilt);
    EXPECT_TRUE(b.thrust_floor) << z;
    EXPECT_DOUBLE_EQ(b.uz, p.m * (0.1 * p.g)) << z;
    EXPECT_EQ(b.theta_d, 0.0) << z;
  }
  // A lateral demand with no vertical support: θd = atan2(ax, 0.1 g) = 84° is clipped to the tilt limit.
  const AttitudeCommand<double> c = position_loop(10.0, 0.0, -p.g, 0.0, 0.0, 0.0, p.m, p.g, kMaxTilt);
  EXPECT_TRUE(c.thrust_floor);
  EXPECT_TRUE(c.tilt_limited);
  EXPECT_DOUBLE_EQ(c.theta_d, kMaxTilt);
  // Above the floor, no flag: uz = m (az + g).
  const AttitudeCommand<double> d = position_loop(0.0, 0.0, -0.5 * p.g, 0.0, 0.0, 0.0, p.m, p.g, kMaxTilt);
  EXPECT_FALSE(d.thrust_floor);
  EXPECT_DOUBLE_EQ(d.uz, p.m * (0.5 * p.g));
}

TEST(Guards, PositionLoopDerivativeAtTheThrustFloorIsZeroInAz) {
  using J = ceres::Jet<double, 1>;
  const QuadParams p = paper_params();
  const AttitudeCommand<J> a =
      position_loop(J(0.0), J(0.0), J(-2.0 * p.g, 0), J(0.0), J(0.0), J(0.0), J(p.m), J(p.g), kMaxTilt);
  EXPECT_TRUE(a.thrust_floor);
  EXPECT_TRUE(std::isfinite(a.uz.v(0)));
  EXPECT_EQ(a.uz.v(0), 0.0);
  EXPECT_TRUE(std::isfinite(a.theta_d.v(0)));
  EXPECT_TRUE(std::isfinite(a.phi_d.v(0)));
}

// ---------------------------------------------------------------- smooth limits of design runs

// θd = atan2(ax, g) at hover (az = 0, ψ = φ = θ = 0): the raw pitch command
// is known in closed form, so the smooth limit x/(1 + (x/L)^8)^(1/8) and the
// gate 1/(1 + (x/L)^16) can be checked against their formulas.
TEST(Guards, SmoothTiltLimitFollowsItsFormulaAndIsDifferentiableThroughTheLimit) {
  using J = ceres::Jet<double, 1>;
  const QuadParams p = paper_params();
  const double L = kMaxTilt;
  for (double ax : {0.5, 2.0, p.g * std::tan(L), 8.0, 30.0}) {
    const double raw = std::atan2(ax, p.g);
    const AttitudeCommand<double> hard = position_loop(ax, 0.0, 0.0, 0.0, 0.0, 0.0, p.m, p.g, L);
    const AttitudeCommand<double> soft = position_loop(ax, 0.0, 0.0, 0.0, 0.0, 0.0, p.m, p.g, L, true);
    const double r = raw / L;
    EXPECT_NEAR(soft.theta_d, raw / std::pow(1.0 + std::pow(r, 8), 0.125), 1e-14) << ax;
    EXPECT_NEAR(soft.gate, 1.0 / (1.0 + std::pow(r, 16)), 1e-14) << ax;
    EXPECT_LT(soft.theta_d, L) << ax;
    EXPECT_EQ(hard.gate, 1.0);                             // the hard loop switches instead
    if (raw <= L / 2) {
      EXPECT_LT(std::abs(soft.theta_d / hard.theta_d - 1.0), 5e-4) << ax;
    }
    EXPECT_EQ(soft.uz, hard.uz) << ax;                     // thrust unchanged
  }
  // At the limit itself: L/2^(1/8) and a gate of 1/2.
  const AttitudeCommand<double> at = position_loop(p.g * std::tan(L), 0.0, 0.0, 0.0, 0.0, 0.0, p.m, p.g, L, true);
  EXPECT_NEAR(at.theta_d, L / std::pow(2.0, 0.125), 1e-12);
  EXPECT_NEAR(at.gate, 0.5, 1e-12);
  // The derivative in ax agrees with central differences at the limit, where
  // the clip's slope jumps from 1/(g(1 + (ax/g)^2)) to 0.
  const double ax0 = p.g * std::tan(L), h = 1e-6;
  const AttitudeCommand<J> d = position_loop(J(ax0, 0), J(0.0), J(0.0), J(0.0), J(0.0), J(0.0), J(p.m), J(p.g), L, true);
  const auto theta_at = [&](double ax) { return position_loop(ax, 0.0, 0.0, 0.0, 0.0, 0.0, p.m, p.g, L, true).theta_d; };
  const auto gate_at = [&](double ax) { return position_loop(ax, 0.0, 0.0, 0.0, 0.0, 0.0, p.m, p.g, L, true).gate; };
  EXPECT_NEAR(d.theta_d.v(0), (theta_at(ax0 + h) - theta_at(ax0 - h)) / (2 * h), 1e-7);
  EXPECT_NEAR(d.gate.v(0), (gate_at(ax0 + h) - gate_at(ax0 - h)) / (2 * h), 1e-7);
  EXPECT_GT(d.theta_d.v(0), 0.0);
  EXPECT_LT(d.gate.v(0), 0.0);
}

// ---------------------------------------------------------------- interval divisor

bool has_nan(const Interval& x) { return std::isnan(x.lower()) || std::isnan(x.upper()); }

TEST(Guards, ZeroWidthZeroDivisorGivesTheWholeLineNotNan) {
  // Boost's own result here is the empty interval [NaN, NaN].
  const Interval zero(0.0);
  EXPECT_TRUE(divisor_contains_zero(zero));
  for (const Interval& x : {Interval(1.0, 2.0), Interval(-2.0, -1.0), Interval(-1.0, 1.0), Interval(0.0)}) {
    const Interval q = x / zero;
    EXPECT_FALSE(has_nan(q));
    EXPECT_TRUE(is_unbounded(q));
    EXPECT_EQ(q.lower(), -std::numeric_limits<double>::infinity());
    EXPECT_EQ(q.upper(), std::numeric_limits<double>::infinity());
    const Interval r = x / 0.0;
    EXPECT_FALSE(has_nan(r));
    EXPECT_TRUE(is_unbounded(r));
  }
  const Interval s = 3.0 / zero;
  EXPECT_FALSE(has_nan(s));
  EXPECT_TRUE(is_unbounded(s));
  Interval t(1.0, 2.0);
  t /= zero;
  EXPECT_FALSE(has_nan(t));
  EXPECT_TRUE(is_unbounded(t));
}

TEST(Guards, ZeroContainingDivisorsGiveTheExtendedQuotients) {
  // [1, 2]/[0, 4] = [1/4, +∞), [−2, −1]/[0, 4] = (−∞, −1/4], [1, 2]/[−1, 3] = whole line.
  const Interval a = Interval(1.0, 2.0) / Interval(0.0, 4.0);
  EXPECT_TRUE(divisor_contains_zero(Interval(0.0, 4.0)));
  EXPECT_LE(a.lower(), 0.25);
  EXPECT_GE(a.lower(), std::nextafter(0.25, 0.0));
  EXPECT_EQ(a.upper(), std::numeric_limits<double>::infinity());
  const Interval b = Interval(-2.0, -1.0) / Interval(0.0, 4.0);
  EXPECT_EQ(b.lower(), -std::numeric_limits<double>::infinity());
  EXPECT_GE(b.upper(), -0.25);
  EXPECT_LE(b.upper(), std::nextafter(-0.25, 0.0));
  const Interval c = Interval(1.0, 2.0) / Interval(-1.0, 3.0);
  EXPECT_TRUE(is_unbounded(c));
  EXPECT_FALSE(has_nan(c));
  // A divisor away from zero: the ordinary quotient, within one ulp outward.
  EXPECT_FALSE(divisor_contains_zero(Interval(4.0, 8.0)));
  const Interval d = Interval(1.0, 2.0) / Interval(4.0, 8.0);
  EXPECT_LE(d.lower(), 0.125);
  EXPECT_GE(d.lower(), std::nextafter(0.125, 0.0));
  EXPECT_GE(d.upper(), 0.5);
  EXPECT_LE(d.upper(), std::nextafter(0.5, 1.0));
  // NaN operands still give the empty interval (not silently the whole line).
  EXPECT_TRUE(has_nan(Interval::empty() / Interval(0.0)));
}

TEST(Guards, DualIntervalDivisionByZeroHasNoNanValueOrGradient) {
  // The branch-and-bound's Dual<Interval>: x/y with y = [0, 0] and ∂y = 1:
  // value and gradient are unbounded enclosures, not NaN.
  using D = verify::Dual<Interval, 1>;
  const D x(Interval(1.0, 2.0));
  const D y = D::variable(Interval(0.0), 0);
  const D q = x / y;
  EXPECT_FALSE(has_nan(q.a));
  EXPECT_TRUE(is_unbounded(q.a));
  EXPECT_FALSE(has_nan(q.v[0]));
}

}  // namespace
}  // namespace qcd
