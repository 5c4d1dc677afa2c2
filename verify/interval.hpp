#pragma once
/// The interval scalar of qcd::verify: Boost.Interval with outward-rounded
/// arithmetic and transcendental functions widened outward (SPEC §8). This is
/// the one place that knows about rounding; it needs round-to-nearest (the
/// default) and does not switch the FPU mode. Targets that include it are
/// still compiled with -frounding-math (verify/CMakeLists.txt) so that the
/// compiler never folds constants in another mode.
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <boost/numeric/interval.hpp>

#include "core/scalar.hpp"

namespace qcd::verify {

/// Basic arithmetic rounded outward without touching the FPU rounding mode:
/// each result of +, −, ×, ÷ and sqrt is computed in round-to-nearest (IEEE:
/// within half an ulp of the exact value) and then moved one ulp outward with
/// nextafter where it is not exact, so [down, up] always contains the exact result.
///
/// Why not Boost's rounded_arith_std (fesetround + the operation): GCC moves
/// and merges floating-point operations across fesetround calls even with
/// -frounding-math (GCC bug 34678), so `downward(); x / y` and `upward(); x / y`
/// became one division and 1/3 came out as a zero-width interval (caught by
/// tests/verify/test_interval.cpp). One ulp of extra width is the price; no
/// rounding-mode state also makes intervals thread-safe and faster.
struct OutwardArith {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  /// The largest double ≤ the exact value whose round-to-nearest is v.
  static double below(double v, bool finite_operands) {
    if (v == kInf) return finite_operands ? std::numeric_limits<double>::max() : kInf;
    return std::nextafter(v, -kInf);
  }
  static double above(double v, bool finite_operands) {
    if (v == -kInf) return finite_operands ? -std::numeric_limits<double>::max() : -kInf;
    return std::nextafter(v, kInf);
  }
  static bool fin(double x, double y) { return std::isfinite(x) && std::isfinite(y); }
  /// Exact rounding error of s = x + y (Knuth's TwoSum): x + y = s + err.
  static double sum_error(double x, double y, double s) {
    const double bb = s - x;
    return (x - (s - bb)) + (y - bb);
  }
  /// Exact error of p = x·y (Dekker's TwoProduct): x·y = p + err, valid
  /// away from overflow and underflow (checked by the callers).
  static double product_error(double x, double y, double p) {
    constexpr double split = 134217729.0;  // 2^27 + 1
    const double cx = split * x, hx = cx - (cx - x), lx = x - hx;
    const double cy = split * y, hy = cy - (cy - y), ly = y - hy;
    return ((hx * hy - p) + hx * ly + lx * hy) + lx * ly;
  }
  static bool safe_for_product(double x, double y, double p) {
    const double ap = std::abs(p);
    return std::abs(x) < 1e150 && std::abs(y) < 1e150 && ap < 1e290 && ap > 1e-290;
  }
  void init() {}
  template <class U>
  double conv_down(const U& v) { return static_cast<double>(v); }  // only exact conversions (double, int) occur
  template <class U>
  double conv_up(const U& v) { return static_cast<double>(v); }
  // Sums and products: the exact error decides the direction, so exact
  // results (0 + 0, 0·x, 2·x) stay exact and structural zeros stay zero.
  double add_down(double x, double y) {
    const double s = x + y;
    if (!std::isfinite(s)) return below(s, fin(x, y));
    return sum_error(x, y, s) < 0.0 ? std::nextafter(s, -kInf) : s;
  }
  double add_up(double x, double y) {
    const double s = x + y;
    if (!std::isfinite(s)) return above(s, fin(x, y));
    return sum_error(x, y, s) > 0.0 ? std::nextafter(s, kInf) : s;
  }
  double sub_down(double x, double y) { return add_down(x, -y); }
  double sub_up(double x, double y) { return add_up(x, -y); }
  double mul_down(double x, double y) {
    if (x == 0.0 || y == 0.0) return 0.0;
    const double p = x * y;
    if (!safe_for_product(x, y, p)) return below(p, fin(x, y));
    return product_error(x, y, p) < 0.0 ? std::nextafter(p, -kInf) : p;
  }
  double mul_up(double x, double y) {
    if (x == 0.0 || y == 0.0) return 0.0;
    const double p = x * y;
    if (!safe_for_product(x, y, p)) return above(p, fin(x, y));
    return product_error(x, y, p) > 0.0 ? std::nextafter(p, kInf) : p;
  }
  double div_down(double x, double y) { return x == 0.0 && y != 0.0 ? 0.0 : below(x / y, fin(x, y)); }
  double div_up(double x, double y) { return x == 0.0 && y != 0.0 ? 0.0 : above(x / y, fin(x, y)); }
  double median(double x, double y) { return 0.5 * (x + y); }
  double sqrt_down(double x) {
    const double r = std::sqrt(x);
    return r == 0.0 ? 0.0 : below(r, std::isfinite(x));
  }
  double sqrt_up(double x) {
    const double r = std::sqrt(x);
    return r == 0.0 ? 0.0 : above(r, std::isfinite(x));
  }
  double int_down(double x) { return std::floor(x); }
  double int_up(double x) { return std::ceil(x); }
};

/// Rounding policy: the outward arithmetic above, and transcendental
/// functions from libm (not correctly rounded) pushed outward by kTranscUlps ulps.
template <class Rounding>
struct WidenedTranscendentals : Rounding {
  static constexpr int kTranscUlps = 4;
  static double down(double v) {
    if (std::isnan(v)) return -std::numeric_limits<double>::infinity();
    for (int i = 0; i < kTranscUlps; ++i) v = std::nextafter(v, -std::numeric_limits<double>::infinity());
    return v;
  }
  static double up(double v) {
    if (std::isnan(v)) return std::numeric_limits<double>::infinity();
    for (int i = 0; i < kTranscUlps; ++i) v = std::nextafter(v, std::numeric_limits<double>::infinity());
    return v;
  }
#define QCD_WIDENED(f)                                     \
  double f##_down(double x) { return down(std::f(x)); }   \
  double f##_up(double x) { return up(std::f(x)); }
  QCD_WIDENED(exp)
  QCD_WIDENED(log)
  QCD_WIDENED(tan)
  QCD_WIDENED(asin)
  QCD_WIDENED(acos)
  QCD_WIDENED(atan)
  QCD_WIDENED(sinh)
  QCD_WIDENED(cosh)
  QCD_WIDENED(tanh)
  QCD_WIDENED(asinh)
  QCD_WIDENED(acosh)
  QCD_WIDENED(atanh)
#undef QCD_WIDENED
  // |sin|, |cos| ≤ 1 exactly, so the widened bounds are clipped to [−1, 1].
  double sin_down(double x) { return std::max(-1.0, down(std::sin(x))); }
  double sin_up(double x) { return std::min(1.0, up(std::sin(x))); }
  double cos_down(double x) { return std::max(-1.0, down(std::cos(x))); }
  double cos_up(double x) { return std::min(1.0, up(std::cos(x))); }
};

namespace ivl = boost::numeric::interval_lib;
using IntervalPolicies =
    ivl::policies<ivl::save_state_nothing<WidenedTranscendentals<OutwardArith>>, ivl::checking_base<double>>;

/// A closed interval [lower, upper] of doubles with guaranteed enclosure.
using Interval = boost::numeric::interval<double, IntervalPolicies>;

/// True when the interval is the whole line or has an infinite end.
inline bool is_unbounded(const Interval& x) { return !std::isfinite(x.lower()) || !std::isfinite(x.upper()); }

/// True when a divisor contains zero: the quotient is then unbounded (or, for
/// a zero-width [0, 0] divisor, the whole line), which is_unbounded() reports.
inline bool divisor_contains_zero(const Interval& y) { return y.lower() <= 0.0 && y.upper() >= 0.0; }

/// Division guard: Boost returns the empty interval — both ends NaN under
/// checking_base — for a zero-width divisor [0, 0] (or the double 0), and the
/// NaN then spreads silently through every later bound. Here that case gives
/// the whole line instead: an enclosure of the (empty) exact result, so every
/// bound built on it stays sound and comes out as "unbounded", never as NaN.
/// Every other case is Boost's division unchanged (x / [0, 2] = [x/2, +inf),
/// x / [−1, 2] = whole line, NaN operands stay empty). Found by argument-
/// dependent lookup (WidenedTranscendentals is a template argument of
/// Interval) and preferred to Boost's templates as non-templates.
inline Interval operator/(const Interval& x, const Interval& y) {
  if (y.lower() == 0.0 && y.upper() == 0.0 && !boost::numeric::empty(x)) return Interval::whole();
  return boost::numeric::operator/(x, y);
}
inline Interval operator/(double x, const Interval& y) {
  if (y.lower() == 0.0 && y.upper() == 0.0 && !std::isnan(x)) return Interval::whole();
  return boost::numeric::operator/(x, y);
}
inline Interval operator/(const Interval& x, double y) {
  if (y == 0.0 && !boost::numeric::empty(x)) return Interval::whole();
  return boost::numeric::operator/(x, y);
}

}  // namespace qcd::verify

namespace qcd {

/// Scalar operations on intervals (core/scalar.hpp): decisions use the
/// midpoint; max, min and sqrt are the interval extensions, so enclosures
/// stay guaranteed.
template <>
struct ScalarOps<verify::Interval> {
  using I = verify::Interval;
  static double value(const I& x) { return boost::numeric::median(x); }
  static I max(const I& a, const I& b) { return boost::numeric::max(a, b); }
  static I min(const I& a, const I& b) { return boost::numeric::min(a, b); }
  static I sqrt_nonneg(const I& x) {
    if (x.upper() <= 0.0) return I(0.0);
    return boost::numeric::sqrt(boost::numeric::max(x, I(0.0)));
  }
};

}  // namespace qcd

namespace Eigen {
template <>
struct NumTraits<qcd::verify::Interval> : GenericNumTraits<qcd::verify::Interval> {
  using Real = qcd::verify::Interval;
  using NonInteger = qcd::verify::Interval;
  using Nested = qcd::verify::Interval;
  using Literal = qcd::verify::Interval;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 4,
    MulCost = 8
  };
  static inline Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static inline Real dummy_precision() { return Real(1e-12); }
  static inline int digits10() { return 15; }
};
}  // namespace Eigen
