// Fractional operators (issue 3, SPEC §6) against closed forms, a direct GL
// sum, the Mittag-Leffler function and finite differences — never against
// the code under test.
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

#include "core/fractional/fractional_operator.hpp"

namespace qcd {

using Jet1 = ceres::Jet<double, 1>;

// Every realisation compiles for each scalar (STYLE: Sophus-style instantiation).
template class FractionalOperator<double>;
template class FractionalOperator<Jet1>;
template class FractionalOperatorWithRate<Jet1>;
template class CaputoDerivative<Jet1>;

namespace {

const double kOrders[] = {-0.8, -0.35, 0.35, 0.65, 1.35, 1.65};

FractionalOptions with_method(FractionalMethod m) {
  FractionalOptions o;
  o.method = m;
  return o;
}

// D^α t^k = Γ(k+1)/Γ(k+1−α) t^(k−α) (SPEC §6).
double power_closed_form(double alpha, int k, double t) {
  return std::tgamma(k + 1.0) / std::tgamma(k + 1.0 - alpha) * std::pow(t, k - alpha);
}

// GL of t^k evaluated at t = 1 with N steps.
double gl_power_at_one(double alpha, int k, int steps) {
  FractionalOperator<double> op(alpha, 1.0 / steps, with_method(FractionalMethod::gl));
  double y = 0.0;
  for (int n = 0; n <= steps; ++n) y = op.step(std::pow(double(n) / steps, k));
  return y;
}

TEST(FractionalClosedForm, GlErrorIsFirstOrderInH) {
  for (double alpha : kOrders) {
    for (int k = 1; k <= 3; ++k) {
      const double exact = power_closed_form(alpha, k, 1.0);
      const double e1 = gl_power_at_one(alpha, k, 1000) - exact;
      const double e2 = gl_power_at_one(alpha, k, 2000) - exact;
      const double ratio = e1 / e2;
      std::printf("alpha %+5.2f k %d: error(h=1e-3) %.3e error(h=5e-4) %.3e ratio %.4f\n", alpha, k, e1, e2, ratio);
      EXPECT_NEAR(ratio, 2.0, 0.2) << "alpha " << alpha << " k " << k;
      EXPECT_LT(std::fabs(e2), 2e-3 * std::max(1.0, std::fabs(exact)));
    }
  }
}

TEST(FractionalCaputo, OfAConstantIsZeroAndOfARampIsItsClosedForm) {
  for (auto m : {FractionalMethod::gl, FractionalMethod::soe, FractionalMethod::oustaloup}) {
    for (double b : {0.35, 0.65, 1.35, 1.65}) {
      const double h = 1e-3;
      CaputoDerivative<double> of_value(b, h, with_method(m), CaputoInput::value);
      FractionalOperator<double> rl(b, h, with_method(m));
      double caputo = 0.0, riemann = 0.0;
      for (int n = 0; n <= 1000; ++n) {
        caputo = of_value.step(3.0);
        riemann = rl.step(3.0);
      }
      EXPECT_EQ(caputo, 0.0) << to_string(m) << " b " << b;
      // The Riemann–Liouville derivative of 3 is 3 t^(−b)/Γ(1−b) ≠ 0: the two differ.
      if (m == FractionalMethod::gl) {
        EXPECT_NEAR(riemann, 3.0 / std::tgamma(1.0 - b), 2e-2 * std::fabs(riemann));
      }
    }
  }
  // Fed with f' = 0 (a constant f), D^b f = I^(1−b) 0 = 0 for every method.
  for (auto m : {FractionalMethod::gl, FractionalMethod::gl_short, FractionalMethod::soe, FractionalMethod::oustaloup,
                 FractionalMethod::oustaloup_refined}) {
    CaputoDerivative<double> of_rate(0.65, 1e-3, with_method(m), CaputoInput::derivative);
    double y = 1.0;
    for (int n = 0; n < 100; ++n) y = of_rate.step(0.0);
    EXPECT_EQ(y, 0.0) << to_string(m);
  }
  // f = 2 + t: Caputo D^b f = t^(1−b)/Γ(2−b), from f and from f' = 1.
  for (double b : {0.35, 0.65}) {
    CaputoDerivative<double> of_value(b, 1e-3, with_method(FractionalMethod::soe), CaputoInput::value);
    CaputoDerivative<double> of_rate(b, 1e-3, with_method(FractionalMethod::soe), CaputoInput::derivative);
    double v = 0, r = 0;
    for (int n = 0; n <= 2000; ++n) {
      v = of_value.step(2.0 + n * 1e-3);
      r = of_rate.step(1.0);
    }
    const double exact = std::pow(2.0, 1.0 - b) / std::tgamma(2.0 - b);
    EXPECT_NEAR(v, exact, 2e-3) << "b " << b;
    EXPECT_NEAR(r, exact, 2e-3) << "b " << b;
  }
}

// --- SOE against full GL ------------------------------------------------------

// Exact GL weights w_j (SPEC §6 recursion) in long double, for checking.
std::vector<long double> exact_gl_weights(double alpha, long count) {
  std::vector<long double> w(static_cast<std::size_t>(count));
  w[0] = 1.0L;
  for (long j = 1; j < count; ++j) w[std::size_t(j)] = w[std::size_t(j - 1)] * (1.0L - (alpha + 1.0L) / j);
  return w;
}

TEST(FractionalSoe, HistoryWeightsMeetTheToleranceOverTheHorizon) {
  const long horizon = 1000000;
  for (double tol : {1e-6, 1e-9}) {
    for (double alpha : {-0.99, -0.8, -0.5, -0.35, -0.1, 0.1, 0.35, 0.5, 0.65, 0.9, 0.99, 1.1, 1.35, 1.65, 1.95}) {
      FractionalOptions o;
      o.tolerance = tol;
      o.horizon = horizon;
      FractionalOperator<double> op(alpha, 1.0, o);  // h = 1: the weights themselves
      const SoeOperator<double>& soe = *op.soe();
      // ≤ 100 terms for T/h ≤ 1e6 (issue 3); orders above 1 at 1e-9 take a few more.
      if (tol >= 1e-6 || alpha <= 1.0) {
        EXPECT_LE(op.terms(), 100) << "alpha " << alpha << " tol " << tol;
      }
      long double w = 1.0L;
      double worst = 0.0;
      long next = 0;
      for (long j = 1; j <= horizon; ++j) {
        w *= 1.0L - (alpha + 1.0L) / j;
        if (j < next) continue;
        next = j < 3000 ? j + 1 : j + j / 500;
        if (j < soe.local_window()) continue;
        worst = std::max(worst, double(std::fabs((soe.weight(j) - w) / w)));
      }
      std::printf("tol %.0e alpha %+5.2f: %d exponentials + %d local, max relative weight error %.2e\n", tol, alpha,
                  soe.exponentials(), soe.local_window(), worst);
      EXPECT_LE(worst, tol) << "alpha " << alpha;
    }
  }
}

// The direct GL sum Σ_(j≤n) w_j f_(n−j) at step n, and the sum Σ_(j≥n0) |w_j f_(n−j)|
// over the history an SOE operator approximates (its promise is tol times that).
struct DirectGl {
  long double value, history;
};
DirectGl direct_gl(const std::vector<long double>& w, const std::vector<double>& f, long n, int n0) {
  DirectGl d{0.0L, 0.0L};
  for (long j = 0; j <= n; ++j) {
    d.value += w[std::size_t(j)] * f[std::size_t(n - j)];
    if (j >= n0) d.history += std::fabs(w[std::size_t(j)] * f[std::size_t(n - j)]);
  }
  return d;
}

double smooth_signal(double t) { return std::sin(0.7 * t) + 0.5 * std::cos(0.13 * t + 0.4); }
double step_signal(double t) { return t >= 31.4159 ? 1.0 : 0.0; }
double sign_signal(double t) { return std::sin(0.9 * t) >= 0.0 ? 1.0 : -1.0; }

TEST(FractionalSoe, AgreesWithFullGlToItsPromiseOverOneHundredThousandSteps) {
  const long steps = 100000;
  const double h = 1e-3;
  double (*signals[])(double) = {smooth_signal, step_signal, sign_signal};
  const char* names[] = {"smooth", "step", "sign"};
  // Sample steps: every one of the first 64, then about 150 log-spaced ones and the last.
  std::vector<long> sample;
  for (long n = 0; n < 64; ++n) sample.push_back(n);
  for (double x = 64; x < steps; x *= 1.06) sample.push_back(long(x));
  sample.push_back(steps - 1);
  for (double tol : {1e-6, 1e-9}) {
    for (double alpha : kOrders) {
      const std::vector<long double> w = exact_gl_weights(alpha, steps);
      const double scale = std::pow(h, -alpha);
      for (int s = 0; s < 3; ++s) {
        std::vector<double> f(static_cast<std::size_t>(steps)), y(static_cast<std::size_t>(steps));
        for (long n = 0; n < steps; ++n) f[std::size_t(n)] = signals[s](n * h);
        FractionalOptions o;
        o.tolerance = tol;
        o.horizon = steps;
        FractionalOperator<double> op(alpha, h, o);
        for (long n = 0; n < steps; ++n) y[std::size_t(n)] = op.step(f[std::size_t(n)]);
        const int n0 = op.soe()->local_window();
        double worst = 0.0, worst_abs = 0.0;
        for (long n : sample) {
          const auto [gl, bound] = direct_gl(w, f, n, n0);
          const double err = std::fabs(y[std::size_t(n)] - double(scale * gl));
          const double promise = tol * double(scale * bound);
          worst_abs = std::max(worst_abs, err);
          if (promise > 0.0) worst = std::max(worst, err / promise);
          // 1e-13 of the output scale for rounding in both sums.
          EXPECT_LE(err, promise + 1e-13 * std::fabs(double(scale * gl)) + 1e-300)
              << names[s] << " alpha " << alpha << " tol " << tol << " n " << n;
        }
        std::printf("tol %.0e alpha %+5.2f %-6s: max |soe - gl| %.2e, max error / promise %.3f (%d terms)\n", tol,
                    alpha, names[s], worst_abs, worst, op.terms());
      }
    }
  }
}

// --- Oustaloup -------------------------------------------------------------------

struct BandError {
  double db = 0.0, deg = 0.0;
};

BandError band_error(const OustaloupFilter<double>& f, double alpha, double lo, double hi) {
  BandError e;
  for (double x = std::log10(lo); x <= std::log10(hi) + 1e-12; x += 0.025) {
    const double w = std::pow(10.0, x);
    const std::complex<double> H = f.frequency_response(w), E = std::pow(std::complex<double>(0.0, w), alpha);
    e.db = std::max(e.db, std::fabs(20.0 * std::log10(std::abs(H) / std::abs(E))));
    e.deg = std::max(e.deg, std::fabs(std::arg(H / E)) * 180.0 / M_PI);
  }
  return e;
}

TEST(FractionalOustaloup, MatchesJOmegaToTheAlphaOverTheCentralTwoDecades) {
  const double wb = 1e-3, wh = 1e3;
  struct Disc {
    Discretisation d;
    double h;
    const char* name;
  };
  // ZOH lags the direct term by half a step; it needs h·ω_h ≪ 1 (see the h = 1e-3 line printed).
  const Disc discs[] = {{Discretisation::tustin, 1e-3, "tustin"},
                        {Discretisation::first_order_hold, 1e-3, "foh"},
                        {Discretisation::zoh, 1e-5, "zoh"}};
  for (bool refined : {false, true}) {
    for (double alpha : kOrders) {
      for (const Disc& d : discs) {
        OustaloupFilter<double> f(alpha, d.h, wb, wh, 5, refined, d.d);
        const BandError centre = band_error(f, alpha, 1e-1, 1e1);
        const BandError edge = band_error(f, alpha, wb, wh);
        std::printf("%s alpha %+5.2f %-6s h %.0e: centre %.4f dB %.3f deg; whole band %.3f dB %.2f deg\n",
                    refined ? "refined  " : "oustaloup", alpha, d.name, d.h, centre.db, centre.deg, edge.db, edge.deg);
        EXPECT_LE(centre.db, 0.1) << alpha << " " << d.name;
        EXPECT_LE(centre.deg, 1.0) << alpha << " " << d.name;
      }
      OustaloupFilter<double> zoh(alpha, 1e-3, wb, wh, 5, refined, Discretisation::zoh);
      const BandError c = band_error(zoh, alpha, 1e-1, 1e1);
      std::printf("%s alpha %+5.2f zoh    h 1e-03: centre %.4f dB %.3f deg (reported, not asserted)\n",
                  refined ? "refined  " : "oustaloup", alpha, c.db, c.deg);
    }
  }
}

TEST(FractionalOustaloup, TimeDomainSteadyStateFollowsTheFrequencyResponse) {
  // A sinusoid at ω = 2 rad/s through the filter: after the in-band transients
  // (poles ≥ 0.1 rad/s) have decayed the output is |H| cos(ωt + arg H) up to the
  // residual of the slowest modes, which scales with ω_b^α.
  for (double alpha : {0.35, 0.65}) {
    for (auto d : {Discretisation::zoh, Discretisation::tustin}) {
      OustaloupFilter<double> f(alpha, 1e-3, 1e-3, 1e3, 5, false, d);
      const double w = 2.0;
      const std::complex<double> H = f.frequency_response(w);
      double worst = 0.0;
      for (long n = 0; n < 200000; ++n) {
        const double t = n * 1e-3;
        const double y = f.gain() * std::cos(w * t) + f.pending();
        f.advance(std::cos(w * t));
        if (t > 190.0) worst = std::max(worst, std::fabs(y - std::abs(H) * std::cos(w * t + std::arg(H))));
      }
      EXPECT_LT(worst, 2e-2 * std::abs(H)) << alpha;
    }
  }
}

// --- Mittag-Leffler relaxation ----------------------------------------------------

// E_α(z) = Σ z^k / Γ(αk + 1), summed in long double until the terms vanish.
double mittag_leffler(double alpha, double z) {
  long double sum = 0.0L;
  for (int k = 0; k < 400; ++k) {
    const long double term =
        (k == 0 ? 1.0L : std::pow((long double)std::fabs(z), (long double)k)) / std::tgamma((long double)(alpha * k + 1.0));
    sum += (z < 0 && k % 2 == 1) ? -term : term;
    if (k > 10 && term < 1e-22L) break;
  }
  return double(sum);
}

TEST(FractionalMittagLeffler, RelaxationMatchesTheSeries) {
  // Published values as an anchor for the series: E_1(−1) = 1/e, E_{1/2}(−1) = e·erfc(1).
  EXPECT_NEAR(mittag_leffler(1.0, -1.0), std::exp(-1.0), 1e-15);
  EXPECT_NEAR(mittag_leffler(0.5, -1.0), std::exp(1.0) * std::erfc(1.0), 1e-13);
  // Caputo D^α y = −y, y(0) = 1 on [0, 5]: with z = y − 1 the Caputo derivative
  // is the RL/GL operator of order α on z (SPEC §5), solved implicitly each step:
  // gain·z_n + pending = −(1 + z_n).
  // GL's first-step error is O(h^α) for this non-smooth solution: h = 1.25e-5.
  const long steps = 400000;
  const double h = 5.0 / steps;
  for (double alpha : {0.65, 0.8}) {
    FractionalOptions o;
    o.tolerance = 1e-9;
    o.horizon = steps + 1;
    FractionalOperator<double> op(alpha, h, o);
    const double g = op.current_gain();
    double worst = 0.0, worst_t = 0.0;
    for (long n = 0; n <= steps; ++n) {
      const double z = n == 0 ? 0.0 : -(1.0 + op.preview(0.0)) / (1.0 + g);
      op.step(z);
      if (n > 2000 && n % 97 != 0) continue;  // the series at every step would dominate the run time
      const double t = n * h;
      const double exact = mittag_leffler(alpha, -std::pow(t, alpha));
      if (std::fabs(1.0 + z - exact) > worst) {
        worst = std::fabs(1.0 + z - exact);
        worst_t = t;
      }
    }
    std::printf("Mittag-Leffler alpha %.2f: max |y - E_a(-t^a)| on [0, 5] = %.2e at t = %.4g (%d terms)\n", alpha,
                worst, worst_t, op.terms());
    EXPECT_LT(worst, 1e-4) << alpha;
  }
}

// --- Jets: d(output)/dα -------------------------------------------------------------

TEST(FractionalJet, DerivativeInTheOrderMatchesCentralDifferences) {
  const double h = 1e-3;
  for (auto m : {FractionalMethod::gl, FractionalMethod::gl_short, FractionalMethod::soe, FractionalMethod::oustaloup,
                 FractionalMethod::oustaloup_refined}) {
    for (double alpha : {-0.35, 0.65, 1.35}) {
      FractionalOptions o = with_method(m);
      o.window = 300;
      auto run = [&](auto order) {
        using T = decltype(order);
        FractionalOperator<T> op(order, h, o);
        T y(0.0);
        for (int n = 0; n < 1500; ++n) y = op.step(T(std::sin(3.0 * n * h) + 0.3));
        return y;
      };
      const Jet1 y = run(Jet1(alpha, 0));
      const double d = 1e-6;
      const double fd = (run(alpha + d) - run(alpha - d)) / (2.0 * d);
      EXPECT_NEAR(y.v[0], fd, 1e-6 * std::max(1.0, std::fabs(fd))) << to_string(m) << " alpha " << alpha;
      EXPECT_NEAR(y.a, run(alpha), 1e-10 * std::max(1.0, std::fabs(y.a)));
    }
  }
}

// --- The rate helpers ------------------------------------------------------------

TEST(FractionalRate, IntegralAndCaputoRatesMatchClosedForms) {
  // e = t²: I^a e = 2 t^(2+a)/Γ(3+a), D^(1−a) e = 2 t^(1+a)/Γ(2+a);
  // ė = 2t: D^b e = 2 t^(2−b)/Γ(3−b), D^(1+b) e = 2 t^(1−b)/Γ(2−b).
  const double a = 0.8, b = 0.65, h = 1e-3;
  for (auto m : {FractionalMethod::gl, FractionalMethod::soe}) {
    auto integral = make_integral_with_rate(a, h, with_method(m));
    auto caputo = make_caputo_with_rate(b, h, with_method(m));
    ValueAndRate<double> i{}, c{};
    for (int n = 0; n <= 2000; ++n) {
      const double t = n * h;
      i = integral.step(t * t);
      c = caputo.step(2.0 * t);
    }
    const double t = 2.0;
    EXPECT_NEAR(i.value, 2 * std::pow(t, 2 + a) / std::tgamma(3 + a), 2e-3);
    EXPECT_NEAR(i.rate, 2 * std::pow(t, 1 + a) / std::tgamma(2 + a), 2e-3);
    EXPECT_NEAR(c.value, 2 * std::pow(t, 2 - b) / std::tgamma(3 - b), 2e-3);
    EXPECT_NEAR(c.rate, 2 * std::pow(t, 1 - b) / std::tgamma(2 - b), 2e-3);
  }
  // GL: the order-(α+1) weights are the backward difference of the order-α ones,
  // so the rate equals the backward difference of the value.
  auto gl = make_integral_with_rate(a, h, with_method(FractionalMethod::gl));
  double previous = 0.0;
  for (int n = 0; n < 500; ++n) {
    const ValueAndRate<double> r = gl.step(std::cos(n * h * 5.0));
    EXPECT_NEAR(r.rate, (r.value - previous) / h, 1e-9 * std::max(1.0, std::fabs(r.rate)));
    previous = r.value;
  }
}

// SOE's rate is the backward difference of its value (fractional_operator.hpp).
// Measured against the direct full-GL sum of order α+1, with the promise an SOE
// operator of order α+1 itself makes: |err| ≤ tol · h^(−α−1) Σ_(j≥n0) |w^(α+1)_j f_(n−j)|.
// Rounding: differencing two values of size |y| divides their rounding by h,
// hence the 1e-13·(|y_n| + |y_(n−1)|)/h floor.
TEST(FractionalRate, SoeBackwardDifferenceMeetsTheOrderPlusOnePromise) {
  const long steps = 50000;  // one 50-s helix at dt_ctrl = 1e-3
  const double h = 1e-3, tol = 1e-6;
  double (*signals[])(double) = {smooth_signal, step_signal, sign_signal};
  const char* names[] = {"smooth", "step", "sign"};
  std::vector<long> sample;
  for (long n = 0; n < 64; ++n) sample.push_back(n);
  for (double x = 64; x < steps; x *= 1.08) sample.push_back(long(x));
  sample.push_back(steps - 1);
  // −0.8 and −0.35 are PFOID-SMC-BS's orders (I^0.8 on e, I^0.35 on ė); the others span the classes.
  for (double alpha : {-0.8, -0.35, -0.1, 0.35, 0.65}) {
    const std::vector<long double> w = exact_gl_weights(alpha + 1.0, steps);
    const double scale = std::pow(h, -(alpha + 1.0));
    for (int s = 0; s < 3; ++s) {
      std::vector<double> f(static_cast<std::size_t>(steps)), rate(f.size()), value(f.size());
      for (long n = 0; n < steps; ++n) f[std::size_t(n)] = signals[s](n * h);
      FractionalOptions o;
      o.tolerance = tol;
      o.horizon = steps;
      FractionalOperatorWithRate<double> op(alpha, h, o);
      ASSERT_FALSE(op.separate_rate_operator());
      for (long n = 0; n < steps; ++n) {
        const ValueAndRate<double> r = op.step(f[std::size_t(n)]);
        value[std::size_t(n)] = r.value;
        rate[std::size_t(n)] = r.rate;
      }
      const int n0 = 16;  // SoeDesign::local
      double worst = 0.0, worst_abs = 0.0;
      for (long n : sample) {
        const auto [gl, bound] = direct_gl(w, f, n, n0);
        const double err = std::fabs(rate[std::size_t(n)] - double(scale * gl));
        const double promise = tol * double(scale * bound);
        const double previous = n > 0 ? std::fabs(value[std::size_t(n - 1)]) : 0.0;
        const double rounding = 1e-13 * (std::fabs(value[std::size_t(n)]) + previous) / h;
        worst_abs = std::max(worst_abs, err);
        if (promise > 0.0) worst = std::max(worst, err / promise);
        EXPECT_LE(err, promise + rounding + 1e-300) << names[s] << " alpha " << alpha << " n " << n;
      }
      std::printf("rate of order %+5.2f from alpha %+5.2f %-6s: max |diff soe - gl| %.2e, max error / promise %.3f\n",
                  alpha + 1.0, alpha, names[s], worst_abs, worst);
    }
  }
}

TEST(FractionalOptionsTest, NamesAndValidation) {
  for (auto m : {FractionalMethod::gl, FractionalMethod::gl_short, FractionalMethod::oustaloup,
                 FractionalMethod::oustaloup_refined, FractionalMethod::soe}) {
    FractionalMethod back{};
    ASSERT_TRUE(parse_fractional_method(to_string(m), &back));
    EXPECT_EQ(back, m);
  }
  FractionalMethod m{};
  EXPECT_FALSE(parse_fractional_method("oustaloop", &m));
  std::string error;
  FractionalOptions o;
  EXPECT_TRUE(o.is_valid(&error));
  o.tolerance = 0.0;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("tolerance"), std::string::npos);
  o = FractionalOptions{};
  o.omega_h = o.omega_b;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_THROW(FractionalOperator<double>(2.5, 1e-3, FractionalOptions{}), std::invalid_argument);
  EXPECT_NO_THROW(FractionalOperator<double>(2.5, 1e-3, with_method(FractionalMethod::gl)));
}

}  // namespace
}  // namespace qcd
