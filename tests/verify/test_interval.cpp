// The interval scalar and the scalars built on it (issue 7): enclosures of
// sin, cos, products and divisions contain sampled values; a zero divisor
// gives an unbounded enclosure, not a crash; the Deviation scalar's
// difference equals the plain difference of two evaluations; Dual's
// derivatives equal central differences.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/euler_model.hpp"
#include "verify/deviation.hpp"
#include "verify/dual.hpp"
#include "verify/interval.hpp"

namespace qcd::verify {
namespace {

constexpr int kSamples = 100000;

// A random interval [a, b] with a < b, spanning up to `span`, centred within ±`range`.
Interval random_interval(std::mt19937_64& rng, double range, double span) {
  std::uniform_real_distribution<double> c(-range, range), w(0.0, span);
  const double mid = c(rng), half = 0.5 * w(rng);
  return Interval(mid - half, mid + half);
}

double sample(std::mt19937_64& rng, const Interval& x) {
  return std::uniform_real_distribution<double>(x.lower(), x.upper())(rng);
}

template <class F, class G>
void check_enclosure_unary(F interval_f, G double_f, double range, double span) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < kSamples; ++i) {
    const Interval x = random_interval(rng, range, span);
    const Interval y = interval_f(x);
    const double xs = i % 10 == 0 ? (i % 20 == 0 ? x.lower() : x.upper()) : sample(rng, x);
    const double ys = double_f(xs);
    ASSERT_LE(y.lower(), ys) << "x in [" << x.lower() << ", " << x.upper() << "], sample " << xs;
    ASSERT_GE(y.upper(), ys) << "x in [" << x.lower() << ", " << x.upper() << "], sample " << xs;
  }
}

TEST(Interval, SinEnclosesSamples) {
  check_enclosure_unary([](const Interval& x) { return sin(x); }, [](double x) { return std::sin(x); }, 20.0, 4.0);
}

TEST(Interval, CosEnclosesSamples) {
  check_enclosure_unary([](const Interval& x) { return cos(x); }, [](double x) { return std::cos(x); }, 20.0, 4.0);
}

TEST(Interval, SinOfAPointIntervalContainsTheLibmValue) {
  // A degenerate interval: the widened bounds still bracket sin(x) of libm.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int i = 0; i < kSamples; ++i) {
    const double x = u(rng);
    const Interval y = sin(Interval(x));
    ASSERT_LE(y.lower(), std::sin(x));
    ASSERT_GE(y.upper(), std::sin(x));
    // Tight: libm's error plus the 4-ulp widening and Boost's range reduction
    // by an enclosure of π (a few ulps of |x|).
    ASSERT_LT(y.upper() - y.lower(), 64 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x)));
  }
}

template <class F, class G>
void check_enclosure_binary(F interval_f, G double_f, bool avoid_zero_divisor) {
  std::mt19937_64 rng(17);
  int checked = 0;
  while (checked < kSamples) {
    const Interval x = random_interval(rng, 10.0, 5.0);
    const Interval y = random_interval(rng, 10.0, 5.0);
    if (avoid_zero_divisor && y.lower() <= 0.0 && y.upper() >= 0.0) continue;
    const Interval z = interval_f(x, y);
    const double xs = sample(rng, x), ys = sample(rng, y);
    const double zs = double_f(xs, ys);
    ASSERT_LE(z.lower(), zs);
    ASSERT_GE(z.upper(), zs);
    ++checked;
  }
}

TEST(Interval, ProductEnclosesSamples) {
  check_enclosure_binary([](const Interval& a, const Interval& b) { return a * b; },
                         [](double a, double b) { return a * b; }, false);
}

TEST(Interval, DivisionEnclosesSamples) {
  check_enclosure_binary([](const Interval& a, const Interval& b) { return a / b; },
                         [](double a, double b) { return a / b; }, true);
}

TEST(Interval, ArithmeticContainsTheExactResult) {
  // 1/3 and 0.1·0.1 are not representable: the enclosure must have positive
  // width and contain the exact rational result, checked in long double
  // (64-bit mantissa, so the exact value's side is decided).
  const Interval third = Interval(1.0) / Interval(3.0);
  EXPECT_LT(third.lower(), third.upper());
  EXPECT_LE(static_cast<long double>(third.lower()) * 3.0L, 1.0L);
  EXPECT_GE(static_cast<long double>(third.upper()) * 3.0L, 1.0L);
  const Interval sq = Interval(0.1) * Interval(0.1);
  const long double exact = static_cast<long double>(0.1) * static_cast<long double>(0.1);  // exact in 64 bits
  EXPECT_LE(static_cast<long double>(sq.lower()), exact);
  EXPECT_GE(static_cast<long double>(sq.upper()), exact);
  EXPECT_LT(sq.lower(), sq.upper());
}

TEST(Interval, ZeroDivisorGivesAnUnboundedEnclosure) {
  const Interval one(1.0);
  const Interval straddle(-1.0, 2.0);
  const Interval q = one / straddle;
  EXPECT_TRUE(is_unbounded(q));
  // 1/[0, 2] = [0.5, +inf): unbounded above, still contains every sample.
  const Interval half_open = one / Interval(0.0, 2.0);
  EXPECT_TRUE(is_unbounded(half_open));
  EXPECT_LE(half_open.lower(), 0.5);
  EXPECT_NO_THROW({ const Interval z = Interval(-1.0, 1.0) / Interval(0.0); (void)z; });
}

// ---------------------------------------------------------------------------
// Deviation: δ of one evaluation == plain difference of two evaluations.

TEST(Deviation, EulerModelMismatchEqualsThePlainDifference) {
  const QuadParams nominal = paper_params();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    QuadParams plant = nominal;
    plant.m *= 1.0 + 0.2 * u(rng);
    plant.Jxx *= 1.0 + 0.2 * u(rng);
    plant.Jyy *= 1.0 + 0.2 * u(rng);
    plant.Jzz *= 1.0 + 0.2 * u(rng);
    plant.l *= 1.0 + 0.05 * u(rng);
    plant.Jr *= 1.0 + 0.3 * u(rng);
    Vec12<double> x;
    for (int i = 0; i < 12; ++i) x(i) = 0.6 * u(rng) * (i % 2 ? 8.0 : 1.0);
    Vec4<double> in;
    in << 11.0 + 10.0 * u(rng), 2.0 * u(rng), 2.0 * u(rng), 0.2 * u(rng);
    const double ob = 200.0 * u(rng);
    const Vec6<double> zero = Vec6<double>::Zero();
    const Vec12<double> plain = euler_derivative(plant, x, in, ob, zero) -
                                euler_derivative(nominal, x, in, ob, zero);
    using D = Deviation<double>;
    QuadParamsTpl<D> p;
    p.g = D(nominal.g);
    p.m = D::parameter(plant.m, nominal.m);
    p.Jxx = D::parameter(plant.Jxx, nominal.Jxx);
    p.Jyy = D::parameter(plant.Jyy, nominal.Jyy);
    p.Jzz = D::parameter(plant.Jzz, nominal.Jzz);
    p.l = D::parameter(plant.l, nominal.l);
    p.Jr = D::parameter(plant.Jr, nominal.Jr);
    Vec12<D> xd;
    for (int i = 0; i < 12; ++i) xd(i) = D(x(i));
    Vec4<D> ud;
    for (int i = 0; i < 4; ++i) ud(i) = D(in(i));
    const Vec12<D> dev = euler_derivative<D, D>(p, xd, ud, D(ob), Vec6<D>::Zero());
    for (int i = 0; i < 12; ++i) {
      const double scale = std::abs(euler_derivative(plant, x, in, ob, zero)(i)) + 1.0;
      ASSERT_NEAR(dev(i).d, plain(i), 1e-12 * scale) << "row " << i;
    }
  }
}

TEST(Deviation, IntervalDifferenceIsTighterThanPlainIntervalDifference) {
  // (1/m − 1/m̂)·u over m ∈ [0.896, 1.344], u ∈ [0, 20]: the true range is
  // [min, max] of a product of a one-signed-per-half factor with u; the
  // Deviation enclosure must contain it and be much narrower than u/m − u/m̂.
  using D = Deviation<Interval>;
  const double mn = 1.12;
  const Interval m(0.896, 1.344), u(0.0, 20.0);
  const D r = D(u) / D::parameter(m, mn);
  const Interval plain = u / m - u / Interval(mn);
  const double true_lo = 20.0 * (1.0 / 1.344 - 1.0 / mn), true_hi = 20.0 * (1.0 / 0.896 - 1.0 / mn);
  EXPECT_LE(r.d.lower(), true_lo);
  EXPECT_GE(r.d.upper(), true_hi);
  EXPECT_LT(r.d.upper() - r.d.lower(), 0.5 * (plain.upper() - plain.lower()));
}

// ---------------------------------------------------------------------------
// Dual: gradients and Hessians against central differences.

template <class T>
T test_function(const T& x, const T& y) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  return sin(x * y) / (T(2.0) + cos(x)) + sqrt(T(1.0) + x * x) * y;
}

TEST(Dual, GradientAndHessianMatchCentralDifferences) {
  using D1 = Dual<double, 2>;
  using D2 = Dual<D1, 2>;
  const double x0 = 0.7, y0 = -1.3, h = 1e-5;
  D2 x(D1::variable(x0, 0)), y(D1::variable(y0, 1));
  x.v[0] = D1(1.0);
  y.v[1] = D1(1.0);
  const D2 r = test_function(x, y);
  auto f = [](double a, double b) { return test_function(a, b); };
  EXPECT_NEAR(r.a.a, f(x0, y0), 1e-15);
  EXPECT_NEAR(r.a.v[0], (f(x0 + h, y0) - f(x0 - h, y0)) / (2 * h), 1e-8);
  EXPECT_NEAR(r.a.v[1], (f(x0, y0 + h) - f(x0, y0 - h)) / (2 * h), 1e-8);
  const double hxx = (f(x0 + h, y0) - 2 * f(x0, y0) + f(x0 - h, y0)) / (h * h);
  const double hxy = (f(x0 + h, y0 + h) - f(x0 + h, y0 - h) - f(x0 - h, y0 + h) + f(x0 - h, y0 - h)) / (4 * h * h);
  EXPECT_NEAR(r.v[0].v[0], hxx, 1e-4);
  EXPECT_NEAR(r.v[0].v[1], hxy, 1e-4);
  EXPECT_NEAR(r.v[1].v[0], hxy, 1e-4);
}

TEST(Dual, IntervalGradientEnclosesPointGradients) {
  using DI = Dual<Interval, 2>;
  const Interval bx(0.2, 0.9), by(-1.5, -1.0);
  const DI r = test_function(DI::variable(bx, 0), DI::variable(by, 1));
  std::mt19937_64 rng(9);
  for (int i = 0; i < 10000; ++i) {
    const double x0 = sample(rng, bx), y0 = sample(rng, by);
    const Dual<double, 2> g = test_function(Dual<double, 2>::variable(x0, 0), Dual<double, 2>::variable(y0, 1));
    ASSERT_TRUE(r.a.lower() <= g.a && g.a <= r.a.upper());
    ASSERT_TRUE(r.v[0].lower() <= g.v[0] && g.v[0] <= r.v[0].upper());
    ASSERT_TRUE(r.v[1].lower() <= g.v[1] && g.v[1] <= r.v[1].upper());
  }
}

}  // namespace
}  // namespace qcd::verify
