// SPEC §13 items 1 and 2 against independent methods: the σ̄ bound with sat
// against its hand-derived piecewise solution, with tanh against RK4 and σ∞
// against a plain bisection; ‖g‖₁ against the closed forms and quadrature of
// |g| built from the residues of s/(kd s² + kp s + ki); the convolution bound
// against a simulation of the error system driven by the worst-case σ.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <vector>

#include "core/fractional/soe.hpp"
#include "verify/proof/error_system.hpp"
#include "verify/proof/sigma_bound.hpp"

namespace qcd::verify::proof {
namespace {

SigmaBoundOptions options_for(Switching sw, double c, double K, double phi, double D, double sigma0) {
  SigmaBoundOptions o;
  o.equation.switching = sw;
  o.equation.c = Interval(c);
  o.equation.K = Interval(K);
  o.equation.boundary_layer = Interval(phi);
  o.equation.drive = Interval(D);
  o.sigma0 = sigma0;
  return o;
}

// The exact σ̄ of the sat law, derived by hand: above Φ, σ̄' = −cσ̄ − K + D,
// so σ̄ = σo + (σ0 − σo)e^{−ct}, σo = (D − K)/c, until it meets Φ at
// tΦ = ln((σ0 − σo)/(Φ − σo))/c (when σo < Φ); below Φ, σ̄' = −(c + K/Φ)σ̄ + D,
// σ̄ = σi + (Φ − σi)e^{−r(t − tΦ)}, r = c + K/Φ, σi = D/r.
struct SatExact {
  double c, K, phi, D, sigma0;
  double outside_rest() const { return (D - K) / c; }
  double inside_rate() const { return c + K / phi; }
  double inside_rest() const { return D / inside_rate(); }
  double layer_time() const {
    const double so = outside_rest();
    if (sigma0 <= phi) return 0.0;
    if (so >= phi) return INFINITY;
    return std::log((sigma0 - so) / (phi - so)) / c;
  }
  double operator()(double t) const {
    const double tl = layer_time();
    if (t < tl) return outside_rest() + (sigma0 - outside_rest()) * std::exp(-c * t);
    const double start = std::min(sigma0, phi);
    return inside_rest() + (start - inside_rest()) * std::exp(-inside_rate() * (t - tl));
  }
  double limit() const { return inside_rest() <= phi ? inside_rest() : outside_rest(); }
  // The first time σ̄ = level (level between the limit and σ0).
  double time_of(double level) const {
    const double tl = layer_time();
    if (level >= phi) return std::log((sigma0 - outside_rest()) / (level - outside_rest())) / c;
    const double start = std::min(sigma0, phi);
    return tl + std::log((start - inside_rest()) / (level - inside_rest())) / inside_rate();
  }
};

void check_sat_against_exact(const SatExact& ex, double* worst_rel) {
  const SigmaBound b = sigma_bound(options_for(Switching::sat, ex.c, ex.K, ex.phi, ex.D, ex.sigma0));
  ASSERT_TRUE(b.covered) << b.reason;
  EXPECT_LE(b.sigma_inf.value.lower(), ex.limit());
  EXPECT_GE(b.sigma_inf.value.upper(), ex.limit());
  EXPECT_LE(b.sigma_inf.value.upper() - b.sigma_inf.value.lower(), 1e-14 * ex.limit());
  for (int i = 0; i <= 4000; ++i) {
    const double t = 0.001 * i;
    const double exact = ex(t), up = b.upper(t);
    ASSERT_GE(up, exact) << "t = " << t;
    // 1e-10 relative, plus a rounding floor of 1e-15·σ∞ where σ̄ is near 0 (σ0 = 0 at t = 0).
    const double rel = (up - exact) / std::max(exact, 1e-3 * ex.limit());
    *worst_rel = std::max(*worst_rel, rel);
    ASSERT_LE(up - exact, 1e-10 * exact + 1e-15 * ex.limit()) << "t = " << t << " exact " << exact << " bound " << up;
    ASSERT_GE(b.step_upper(t), up);
  }
  if (ex.sigma0 < ex.limit()) {  // rising: σ̄ is below every level ≥ σ0 from the start
    EXPECT_EQ(b.time_to_reach(ex.sigma0).time, 0.0);
    if (ex.sigma0 > 0.0) {
      EXPECT_FALSE(b.time_to_reach(0.5 * ex.sigma0).covered);  // σ̄ rises: never below σ0
    }
    return;
  }
  // time_to_reach: an upper bound of the exact first time, tight.
  for (double frac : {0.9, 0.5, 0.1, 1e-3, 1e-6}) {
    const double level = ex.limit() + frac * (ex.sigma0 - ex.limit());
    const TimeBound tb = b.time_to_reach(level);
    ASSERT_TRUE(tb.covered) << tb.reason;
    const double exact = ex.time_of(level);
    EXPECT_GE(tb.time, exact) << level;
    EXPECT_LE(tb.time - exact, 1e-9 * (1.0 + exact)) << level;
  }
  EXPECT_FALSE(b.time_to_reach(b.sigma_inf.value.lower()).covered);
}

TEST(ProofSigmaBound, SatContainsTheExactPiecewiseSolutionTightly) {
  double worst = 0.0;
  // σ∞ inside the layer: two regimes (outside, then inside).
  check_sat_against_exact({2.0, 3.0, 0.1, 1.5, 5.0}, &worst);
  // σ∞ outside the layer: D > cΦ + K, one regime.
  check_sat_against_exact({1.0, 0.5, 0.2, 2.0, 4.0}, &worst);
  // K = 0: a linear ODE.
  check_sat_against_exact({0.7, 0.0, 0.3, 0.2, 2.0}, &worst);
  // Starting inside the layer.
  check_sat_against_exact({3.0, 2.0, 0.5, 0.4, 0.45}, &worst);
  // Rising towards σ∞ from below (inside the layer: σ̄ = σi + (σ0 − σi)e^{−rt}).
  check_sat_against_exact({3.0, 2.0, 0.5, 0.4, 0.01}, &worst);
  check_sat_against_exact({3.0, 2.0, 0.5, 0.4, 0.0}, &worst);
  std::printf("sat: worst relative excess of the bound over the exact σ̄: %.3g\n", worst);
}

// The root of h(σ) = cσ + K tanh(σ/Φ) − D by plain double bisection: its final bracket.
struct Bracket {
  double lo, hi;
};
Bracket bisect_root(double c, double K, double phi, double D) {
  double lo = 0.0, hi = D / c + 1.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    (c * mid + K * std::tanh(mid / phi) - D < 0.0 ? lo : hi) = mid;
  }
  return {lo, hi};
}

TEST(ProofSigmaBound, TanhBoundsRk4AndSigmaInfContainsTheBisectionRoot) {
  struct Case { double c, K, phi, D, sigma0; };
  double worst_factor = 1.0;
  for (const Case& k : {Case{1.5, 4.0, 0.2, 2.5, 3.0}, Case{0.5, 1.0, 0.05, 0.3, 10.0}, Case{4.0, 8.0, 1.0, 0.0, 2.0},
                        Case{2.0, 1.0, 0.1, 3.0, 0.2}}) {
    const SigmaBound b = sigma_bound(options_for(Switching::tanh, k.c, k.K, k.phi, k.D, k.sigma0));
    ASSERT_TRUE(b.covered) << b.reason;
    const Bracket br = bisect_root(k.c, k.K, k.phi, k.D);
    const double root = 0.5 * (br.lo + br.hi);
    EXPECT_LE(b.sigma_inf.value.lower(), br.hi);  // the two brackets meet
    EXPECT_GE(b.sigma_inf.value.upper(), br.lo);
    EXPECT_LE(b.sigma_inf.value.upper() - b.sigma_inf.value.lower(), 1e-14 * (root + k.phi));
    // RK4, h = 1e-4 (error ~1e-16 here), compared every 0.01 s.
    auto f = [&](double s) { return -k.c * s - k.K * std::tanh(s / k.phi) + k.D; };
    double s = k.sigma0;
    const double h = 1e-4;
    const double level = root + 0.01 * (k.sigma0 - root);
    double t_level = -1.0;  // the first RK4 time with σ̄ ≤ level
    for (int n = 0; n <= 80000; ++n) {
      const double t = n * h;
      if (n % 100 == 0) {
        const double up = b.upper(t);
        ASSERT_GE(up, s - 1e-13 * (1.0 + s)) << "t = " << t;
        // Within a small factor of σ̄ − σ∞ on the transient, of σ̄ itself overall; the
        // tail is σ∞'s upper end or (D = 0: σ∞ = 0 is approached, never reached) the
        // last level, relative_tolerance·(σ∞ + Φ) above it.
        ASSERT_LE(up, s * (1.0 + 1e-4) + 1e-10 * (root + k.phi)) << "t = " << t << " rk4 " << s;
        if (s - root > 1e-6 * (root + k.phi) && k.sigma0 > root)
          worst_factor = std::max(worst_factor, (up - root) / (s - root));
      }
      if (t_level < 0.0 && s <= level) t_level = t;
      const double k1 = f(s), k2 = f(s + 0.5 * h * k1), k3 = f(s + 0.5 * h * k2), k4 = f(s + h * k3);
      s += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    if (k.sigma0 > root) {
      // time_to_reach: at or after the RK4 crossing (within one step), and close to it.
      const TimeBound tb = b.time_to_reach(level);
      ASSERT_TRUE(tb.covered) << tb.reason;
      EXPECT_GE(tb.time, t_level - h);
      EXPECT_LE(tb.time, t_level + 1e-3 * t_level);
    }
  }
  EXPECT_LE(worst_factor, 1.0 + 1e-5);
  std::printf("tanh: worst (bound − σ∞)/(σ̄_rk4 − σ∞) on the transient: 1 + %.3g\n", worst_factor - 1.0);
}

TEST(ProofSigmaBound, NotCoveredSaysWhy) {
  SigmaBound b = sigma_bound(options_for(Switching::tanh, 0.0, 1.0, 0.1, 1.0, 1.0));
  EXPECT_FALSE(b.covered);
  EXPECT_NE(b.reason.find("no finite σ∞"), std::string::npos) << b.reason;
  EXPECT_TRUE(std::isinf(b.upper(1.0)));
  b = sigma_bound(options_for(Switching::sign, 1.0, 1.0, 0.1, 1.0, 1.0));
  EXPECT_FALSE(b.covered);
  EXPECT_NE(b.reason.find("sign"), std::string::npos);
  EXPECT_FALSE(sigma_inf(options_for(Switching::sat, 1.0, 1.0, -0.1, 1.0, 1.0).equation).covered);
}

TEST(ProofSigmaBound, ReportsSayNotCoveredInsteadOfANumber) {
  const SigmaBound bad = sigma_bound(options_for(Switching::tanh, -1.0, 1.0, 0.1, 1.0, 1.0));
  EXPECT_NE(bad.brief_report().find("not covered"), std::string::npos);
  EXPECT_EQ(bad.brief_report().find("nan"), std::string::npos);
  const SigmaBound good = sigma_bound(options_for(Switching::tanh, 1.0, 1.0, 0.1, 1.0, 2.0));
  EXPECT_EQ(good.brief_report().find("nan"), std::string::npos) << good.brief_report();
  EXPECT_EQ(good.brief_report().find("not covered"), std::string::npos) << good.brief_report();
  ErrorSystemOptions o;
  o.type = ControllerType::pid_smc;
  o.gains.kd = 0.0;
  const ErrorSystem sys = error_system(o);
  EXPECT_NE(sys.brief_report().find("not covered"), std::string::npos);
  const ErrorBound eb = error_bound(sys, good, 0.1, 1.0);
  EXPECT_FALSE(eb.covered);
  EXPECT_EQ(eb.error, 0.0);
}

TEST(ProofSigmaBound, AnIntervalOfConstantsBoundsEveryPointInIt) {
  // Over c ∈ [1.8, 2.2], K ∈ [2.5, 3.0], Φ ∈ [0.09, 0.11], D ∈ [1.2, 1.5] the
  // bound lies above the exact sat solution at every corner.
  SigmaBoundOptions o = options_for(Switching::sat, 2.0, 3.0, 0.1, 1.5, 5.0);
  o.equation.c = Interval(1.8, 2.2);
  o.equation.K = Interval(2.5, 3.0);
  o.equation.boundary_layer = Interval(0.09, 0.11);
  o.equation.drive = Interval(1.2, 1.5);
  const SigmaBound b = sigma_bound(o);
  ASSERT_TRUE(b.covered);
  for (double c : {1.8, 2.2})
    for (double K : {2.5, 3.0})
      for (double phi : {0.09, 0.11})
        for (double D : {1.2, 1.5}) {
          const SatExact ex{c, K, phi, D, 5.0};
          EXPECT_LE(b.sigma_inf.value.lower(), ex.limit());
          EXPECT_GE(b.sigma_inf.value.upper(), ex.limit());
          for (int i = 0; i <= 300; ++i) ASSERT_GE(b.upper(0.01 * i), ex(0.01 * i));
        }
}

TEST(ProofSigmaBound, ChannelConstantsFollowTheClosedLoops) {
  // SPEC §5: SMC-BS ṡ = −βλs − βk ψ − d; PID-SMC and PFOID (first order)
  // σ̇ = −kd βλσ − kd βk ψ − kd d (core/controllers/pid_smc.hpp divides u's
  // bracket by β kd, so the kd stays in front).
  ChannelGains<double> g;
  g.kd = 2.5;
  g.lambda = 3.0;
  g.k = 0.4;
  const Interval beta(40.0, 44.0), dplus(0.5, 0.7);
  const SigmaEquation smc = sigma_equation(ControllerType::smc_bs, g, Switching::sat, 0.1, beta, dplus);
  EXPECT_LE(smc.c.lower(), 120.0);
  EXPECT_GE(smc.c.upper(), 132.0);
  EXPECT_LE(smc.drive.lower(), 0.5);
  EXPECT_GE(smc.drive.upper(), 0.7);
  const SigmaEquation pid = sigma_equation(ControllerType::pid_smc, g, Switching::tanh, 0.1, beta, dplus);
  EXPECT_LE(pid.c.lower(), 300.0);
  EXPECT_GE(pid.c.upper(), 330.0);
  EXPECT_LE(pid.K.lower(), 40.0);
  EXPECT_GE(pid.K.upper(), 44.0);
  EXPECT_LE(pid.drive.lower(), 1.25);
  EXPECT_GE(pid.drive.upper(), 1.75);
  EXPECT_LT(pid.c.upper() - pid.c.lower(), 30.0 + 1e-12);
}

// ---- σ → e ----

// The PID-SMC kernels from the residues of G(s) = s/(kd(s − s1)(s − s2))
// (complex roots allowed): g = Σ s_i e^{s_i t}/(kd ∏(s_i − s_j)), g' the same
// with s_i²; a double root s0: g = (1 + s0 t)e^{s0 t}/kd, g' = (2 s0 + s0² t)e^{s0 t}/kd.
struct PidResidues {
  double kp, ki, kd;
  std::complex<double> s1, s2;
  bool double_root = false;
  PidResidues(double kp_, double ki_, double kd_) : kp(kp_), ki(ki_), kd(kd_) {
    const std::complex<double> disc = std::sqrt(std::complex<double>(kp * kp - 4.0 * kd * ki));
    s1 = (-kp + disc) / (2.0 * kd);
    s2 = (-kp - disc) / (2.0 * kd);
    double_root = kp * kp == 4.0 * kd * ki;
  }
  double g(double t, int power = 1) const {
    if (double_root) {
      const double s0 = s1.real();
      const double e = std::exp(s0 * t);
      return power == 1 ? (1.0 + s0 * t) * e / kd : (2.0 * s0 + s0 * s0 * t) * e / kd;
    }
    const auto r1 = std::pow(s1, power) * std::exp(s1 * t) / (s1 - s2);
    const auto r2 = std::pow(s2, power) * std::exp(s2 * t) / (s2 - s1);
    return (r1 + r2).real() / kd;
  }
  // The slowest decay rate (ki = 0: the root s = 0 cancels against the zero of G).
  double decay() const { return ki == 0.0 ? kp / kd : -std::max(s1.real(), s2.real()); }
};

// ∫₀^∞ |f| by 20-point Gauss–Legendre on panels of width ≤ w, each panel
// split at the sign changes of f (located by bisection).
double l1_by_quadrature(const std::function<double(double)>& f, double horizon, double w) {
  std::vector<double> x, wt;
  gauss_legendre(20, &x, &wt);
  auto panel = [&](double a, double b) {
    double acc = 0.0;
    for (int i = 0; i < 20; ++i) acc += wt[i] * f(0.5 * (a + b) + 0.5 * (b - a) * x[i]);
    return std::abs(0.5 * (b - a) * acc);
  };
  double total = 0.0;
  for (double a = 0.0; a < horizon; a += w) {
    const double b = std::min(horizon, a + w);
    const double fa = f(a), fb = f(b);
    if ((fa > 0.0 && fb < 0.0) || (fa < 0.0 && fb > 0.0)) {
      double lo = a, hi = b;
      for (int i = 0; i < 100; ++i) {
        const double m = 0.5 * (lo + hi);
        ((f(m) > 0.0) == (fa > 0.0) ? lo : hi) = m;
      }
      total += panel(a, lo) + panel(lo, b);
    } else {
      total += panel(a, b);
    }
  }
  return total;
}

ErrorSystem system_for(ControllerType type, double kp, double ki, double kd, double eta) {
  ErrorSystemOptions o;
  o.type = type;
  o.gains.kp = kp;
  o.gains.ki = ki;
  o.gains.kd = kd;
  o.gains.eta = eta;
  return error_system(o);
}

void expect_encloses_tightly(const Interval& x, double truth, double rel, const char* what) {
  EXPECT_LE(x.lower(), truth * (1.0 + 1e-13)) << what;  // quadrature is accurate to ~1e-14
  EXPECT_GE(x.upper(), truth * (1.0 - 1e-13)) << what;
  EXPECT_LE(x.upper() - x.lower(), rel * truth) << what;
  EXPECT_LE(std::abs(0.5 * (x.lower() + x.upper()) - truth), rel * truth) << what;
}

TEST(ProofErrorSystem, SmcBsNormIsOneOverEta) {
  for (double eta : {0.3, 1.0, 2.5, 40.0}) {
    const ErrorSystem s = system_for(ControllerType::smc_bs, 0, 0, 1, eta);
    ASSERT_TRUE(s.covered) << s.reason;
    EXPECT_LE(s.error.norm().lower(), 1.0 / eta);
    EXPECT_GE(s.error.norm().upper(), 1.0 / eta);
    EXPECT_LE(s.error.norm().upper() - s.error.norm().lower(), 1e-15 / eta);
    // ė = σ − ηe: the kernel −η e^{−ηt} has ‖·‖₁ = 1.
    EXPECT_LE(s.rate.norm().lower(), 1.0);
    EXPECT_GE(s.rate.norm().upper(), 1.0);
  }
}

TEST(ProofErrorSystem, PidSmcNormsMatchClosedFormsAndQuadrature) {
  struct Case { double kp, ki, kd; const char* name; };
  double worst = 0.0;
  for (const Case& k : {Case{5.0, 4.0, 1.0, "overdamped"}, Case{1.0, 4.0, 0.5, "underdamped"},
                        Case{0.3, 9.0, 1.0, "lightly damped"}, Case{4.0, 4.0, 1.0, "critical"},
                        Case{2.0, 0.0, 0.8, "ki = 0"}, Case{12.0, 30.0, 1.3, "seed-like"}}) {
    const ErrorSystem s = system_for(ControllerType::pid_smc, k.kp, k.ki, k.kd, 1.0);
    ASSERT_TRUE(s.covered) << k.name << ": " << s.reason;
    const PidResidues r(k.kp, k.ki, k.kd);
    const double horizon = 45.0 / r.decay();
    const double w = std::min(0.05, 0.2 / std::max(1.0, std::abs(r.s1)));
    const double g1 = l1_by_quadrature([&](double t) { return r.g(t, 1); }, horizon, w);
    const double g2 = l1_by_quadrature([&](double t) { return r.g(t, 2); }, horizon, w);
    // Closed forms derived from the extremum of z = ∫g (z_max, lobes geometric with ρ):
    // ‖g‖₁ = 2 z_max (overdamped, critical), 2 z(t0)/(1 − ρ) (underdamped), 1/kp (ki = 0).
    double closed = 0.0;
    const double disc = k.kp * k.kp - 4 * k.kd * k.ki;
    if (k.ki == 0.0) {
      closed = 1.0 / k.kp;
    } else if (disc > 0) {
      const double p1 = -r.s1.real(), p2 = -r.s2.real(), ts = std::log(p2 / p1) / (p2 - p1);
      closed = 2.0 * (std::exp(-p1 * ts) - std::exp(-p2 * ts)) / (k.kd * (p2 - p1));
    } else if (disc == 0) {
      closed = 2.0 / (k.kd * (k.kp / (2 * k.kd)) * std::exp(1.0));
    } else {
      const double a = k.kp / (2 * k.kd), om = std::sqrt(-disc) / (2 * k.kd), t0 = std::atan(om / a) / om;
      closed = 2.0 * std::exp(-a * t0) / (k.kd * std::sqrt(k.ki / k.kd) * (1.0 - std::exp(-a * M_PI / om)));
    }
    EXPECT_NEAR(g1, closed, 1e-12 * closed) << k.name;
    expect_encloses_tightly(s.error.norm(), g1, 1e-9, k.name);
    expect_encloses_tightly(s.rate.norm(), g2, 1e-9, k.name);
    worst = std::max({worst, (s.error.norm().upper() - s.error.norm().lower()) / g1,
                      (s.rate.norm().upper() - s.rate.norm().lower()) / g2});
    // A(s) = ∫₀ˢ|g| at a few lags against the same quadrature.
    for (double lag : {0.05, 0.7, 2.3, 6.0}) {
      const double q = l1_by_quadrature([&](double t) { return r.g(t, 1); }, lag, w);
      const Interval A = s.error.cumulative(lag);
      EXPECT_LE(A.lower(), q * (1 + 1e-12)) << k.name << " lag " << lag;
      EXPECT_GE(A.upper(), q * (1 - 1e-12)) << k.name << " lag " << lag;
    }
  }
  std::printf("PID-SMC: worst relative width of ‖g‖₁, ‖g'‖₁: %.3g\n", worst);
}

TEST(ProofErrorSystem, PfoidAndSecondOrderAreNotCovered) {
  ErrorSystemOptions o;
  o.type = ControllerType::pfoid_smc_bs;
  const ErrorSystem s = error_system(o);
  EXPECT_FALSE(s.covered);
  EXPECT_NE(s.reason.find("SOE"), std::string::npos);
  const ErrorBound eb = error_bound(s, SigmaBound{}, 0.0, 1.0);
  EXPECT_FALSE(eb.covered);
  EXPECT_FALSE(system_for(ControllerType::pid_smc, -1.0, 1.0, 1.0, 1.0).covered);
}

// RK4 of the error system x' = A x + B σ(τ) from e(0) = e0 (z(0) = 0), σ a
// function of time evaluated at the stages; returns (e(T), ė(T) with σ(T) given).
struct Simulated {
  double e, e_dot;
};
Simulated simulate(ControllerType type, double kp, double ki, double kd, double eta, double e0,
                   const std::function<double(double)>& sigma, double sigma_T, double T, double h) {
  double z = 0.0, e = e0;
  auto rhs = [&](double t, double zz, double ee, double* dz, double* de) {
    const double s = sigma(t);
    if (type == ControllerType::smc_bs) {
      *dz = 0.0;
      *de = -eta * ee + s;
    } else {
      *dz = ee;
      *de = (s - kp * ee - ki * zz) / kd;
    }
  };
  const long n = std::lround(T / h);
  for (long i = 0; i < n; ++i) {
    const double t = i * h;
    double z1, e1, z2, e2, z3, e3, z4, e4;
    rhs(t, z, e, &z1, &e1);
    rhs(t + 0.5 * h, z + 0.5 * h * z1, e + 0.5 * h * e1, &z2, &e2);
    rhs(t + 0.5 * h, z + 0.5 * h * z2, e + 0.5 * h * e2, &z3, &e3);
    rhs(t + h, z + h * z3, e + h * e3, &z4, &e4);
    z += h / 6 * (z1 + 2 * z2 + 2 * z3 + z4);
    e += h / 6 * (e1 + 2 * e2 + 2 * e3 + e4);
  }
  const double e_dot = type == ControllerType::smc_bs ? sigma_T - eta * e : (sigma_T - kp * e - ki * z) / kd;
  return {e, e_dot};
}

double sign_of(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

TEST(ProofErrorBound, WorstCaseSigmaAttainsTheBound) {
  // σ̄ of the sat law (c = 2, K = 3, Φ = 0.1, D = 1.5 from 5): exact solution known (SatExact).
  // A second, rising from 0 (c = 3, K = 2, Φ = 0.5, D = 0.4).
  const SatExact falling{2.0, 3.0, 0.1, 1.5, 5.0}, rising{3.0, 2.0, 0.5, 0.4, 0.0};
  const SigmaBound b_falling =
      sigma_bound(options_for(Switching::sat, falling.c, falling.K, falling.phi, falling.D, falling.sigma0));
  const SigmaBound b_rising =
      sigma_bound(options_for(Switching::sat, rising.c, rising.K, rising.phi, rising.D, rising.sigma0));
  ASSERT_TRUE(b_falling.covered);
  ASSERT_TRUE(b_rising.covered);
  ASSERT_TRUE(b_rising.segments.front().rising);
  struct Case { ControllerType type; double kp, ki, kd, eta, T; const char* name; bool from_rest = false; };
  const double e0 = 0.3, h = 1e-5;
  double worst_pc = 0.0, worst_exact = 0.0, worst_rate = 0.0;
  for (const Case& k : {Case{ControllerType::smc_bs, 0, 0, 1, 2.0, 1.5, "SMC-BS"},
                        Case{ControllerType::pid_smc, 5.0, 4.0, 1.0, 1.0, 2.0, "PID-SMC overdamped"},
                        Case{ControllerType::pid_smc, 1.0, 4.0, 0.5, 1.0, 2.5, "PID-SMC underdamped"},
                        Case{ControllerType::pid_smc, 1.0, 4.0, 0.5, 1.0, 2.0, "PID-SMC underdamped, σ̄ rising", true}}) {
    const SatExact& ex = k.from_rest ? rising : falling;
    const SigmaBound& b = k.from_rest ? b_rising : b_falling;
    const ErrorSystem sys = system_for(k.type, k.kp, k.ki, k.kd, k.eta);
    ASSERT_TRUE(sys.covered) << sys.reason;
    const double T = k.T;
    const ErrorBound bound = error_bound(sys, b, e0, T);
    ASSERT_TRUE(bound.covered) << bound.reason;
    // The impulse response from the test's own formulas.
    const PidResidues r(k.kp, k.ki, k.kd);
    auto g = [&](double t) { return k.type == ControllerType::smc_bs ? std::exp(-k.eta * t) : r.g(t, 1); };
    auto gd = [&](double t) { return k.type == ControllerType::smc_bs ? -k.eta * std::exp(-k.eta * t) : r.g(t, 2); };
    // e(T): σ aligned with the free response's sign times sign g(T − τ).
    const double s_e = sign_of(e0 * g(T));
    for (int exact = 0; exact < 2; ++exact) {
      auto level = [&](double t) { return exact ? ex(t) : b.step_upper(t); };
      const Simulated sim = simulate(
          k.type, k.kp, k.ki, k.kd, k.eta, e0, [&](double t) { return s_e * level(t) * sign_of(g(T - t)); }, 0.0, T,
          h);
      EXPECT_LE(std::abs(sim.e), bound.error * (1 + 1e-9)) << k.name;
      const double gap = (bound.error - std::abs(sim.e)) / bound.error;
      (exact ? worst_exact : worst_pc) = std::max(exact ? worst_exact : worst_pc, gap);
      // Against its own (step) input the convolution is exact up to RK4's error at the
      // input's jumps; against the exact σ̄ it is above by at most the level ratio.
      EXPECT_LE(gap, exact ? SigmaBoundOptions{}.level_ratio : 1e-6) << k.name << (exact ? " exact σ̄" : " step σ̄");
    }
    // ė(T): ė = feedthrough·σ(T) + (g' ∗ σ)(T) + free_scale·e(0)·g'(T); the sign of
    // e(0) is a choice as well: align everything with +.
    const double e0r = sign_of(gd(T)) * e0;  // free part free_scale·e0r·g'(T) > 0
    const Simulated sim = simulate(
        k.type, k.kp, k.ki, k.kd, k.eta, e0r, [&](double t) { return b.step_upper(t) * sign_of(gd(T - t)); },
        b.upper(T), T, h);
    EXPECT_LE(std::abs(sim.e_dot), bound.error_rate * (1 + 1e-9)) << k.name;
    const double rate_gap = (bound.error_rate - std::abs(sim.e_dot)) / bound.error_rate;
    worst_rate = std::max(worst_rate, rate_gap);
    EXPECT_LE(rate_gap, 1e-6) << k.name << " ė";
  }
  std::printf("error_bound: worst gap to the simulated worst case: %.3g (step σ̄), %.3g (exact σ̄), %.3g (ė)\n",
              worst_pc, worst_exact, worst_rate);
}

TEST(ProofErrorBound, FromATimeOnBoundsEveryLaterTimeAndTendsToTheUltimateBound) {
  const SatExact ex{2.0, 3.0, 0.1, 1.5, 5.0};
  const SigmaBound b = sigma_bound(options_for(Switching::sat, ex.c, ex.K, ex.phi, ex.D, ex.sigma0));
  struct Case { ControllerType type; double kp, ki, kd, eta, ultimate_norm; const char* name; };
  // ‖g‖₁ from the closed forms checked above: 1/η, and for kp = 5, ki = 4, kd = 1 (p = 1, 4,
  // t* = ln 4/3) 2(e^{−t*} − e^{−4t*})/3.
  const double ts = std::log(4.0) / 3.0;
  const double pid_norm = 2.0 * (std::exp(-ts) - std::exp(-4.0 * ts)) / 3.0;
  double worst = 1.0;
  for (const Case& k : {Case{ControllerType::smc_bs, 0, 0, 1, 2.0, 0.5, "SMC-BS"},
                        Case{ControllerType::pid_smc, 5.0, 4.0, 1.0, 1.0, pid_norm, "PID-SMC overdamped"}}) {
    const ErrorSystem sys = system_for(k.type, k.kp, k.ki, k.kd, k.eta);
    for (double t_from : {1.0, 3.0}) {
      const ErrorBound from = error_bound_from(sys, b, 0.3, t_from);
      ASSERT_TRUE(from.covered) << from.reason;
      // Every later pointwise bound lies below it, and it is not far above their maximum.
      double sup_e = 0.0, sup_rate = 0.0;
      for (int i = 0; i <= 8; ++i) {
        const ErrorBound at = error_bound(sys, b, 0.3, t_from + 0.375 * i);
        ASSERT_LE(at.error, from.error) << k.name << " t = " << t_from + 0.375 * i;
        ASSERT_LE(at.error_rate, from.error_rate) << k.name << " t = " << t_from + 0.375 * i;
        sup_e = std::max(sup_e, at.error);
        sup_rate = std::max(sup_rate, at.error_rate);
      }
      std::printf("%s from %.1f s: |e| %.4g (pointwise max %.4g), |ė| %.4g (%.4g)\n", k.name, t_from, from.error, sup_e,
                  from.error_rate, sup_rate);
      // Past σ̄'s transient (settled to rounding by 3 s) it is tight.
      if (t_from >= 3.0) {
        EXPECT_LE(from.error, 1.03 * sup_e) << k.name;
        EXPECT_LE(from.error_rate, 1.03 * sup_rate) << k.name;
        worst = std::max({worst, from.error / sup_e, from.error_rate / sup_rate});
      }
    }
    // Long after the transient: σ∞·‖g‖₁ (σ∞ = D/(c + K/Φ), the exact limit).
    const ErrorBound late = error_bound_from(sys, b, 0.3, 60.0);
    ASSERT_TRUE(late.covered);
    EXPECT_GE(late.error, ex.limit() * k.ultimate_norm);
    EXPECT_LE(late.error, ex.limit() * k.ultimate_norm * (1.0 + 1e-9)) << k.name;
  }
  std::printf("error_bound_from: worst ratio to the largest later pointwise bound past the transient: %.4f\n", worst);
}

}  // namespace
}  // namespace qcd::verify::proof
