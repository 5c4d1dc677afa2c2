// SPEC §11 requirements (issue 16): robustness of each operator and of
// nested formulas against values computed by hand on small sampled signals,
// the smooth robustness converging to the exact one as τ → 0 at the rate
// derived below, its gradient against central differences, and formula
// errors naming their column.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <ceres/jet.h>

#include "core/requirements.hpp"
#include "core/run_signals.hpp"

namespace qcd {
namespace {

const std::vector<std::string> kNames = {"x", "y", "x_ref"};

// t = 0 … 5 s, x rises to 3 and comes back, y = 1 − t/5, x_ref = 1.
SignalTable<double> table() {
  SignalTable<double> s;
  s.t = {0, 1, 2, 3, 4, 5};
  s.columns = {{0, 1, 2, 3, 2, 1}, {1.0, 0.8, 0.6, 0.4, 0.2, 0.0}, {1, 1, 1, 1, 1, 1}};
  return s;
}

double rho(const std::string& text, const SignalTable<double>& s = table()) {
  Requirement r;
  FormulaError e;
  EXPECT_TRUE(Requirement::parse(text, kNames, &r, &e)) << text << ": column " << e.column << ": " << e.message;
  return r.robustness(s);
}

TEST(Requirements, EachOperatorAgainstHandComputedValues) {
  EXPECT_DOUBLE_EQ(rho("x <= 2.5"), 2.5);                   // 2.5 − x(0)
  EXPECT_DOUBLE_EQ(rho("x >= -1"), 1.0);                    // x(0) − (−1)
  EXPECT_DOUBLE_EQ(rho("always (x <= 2.5)"), -0.5);         // min over t of 2.5 − x: at t = 3
  EXPECT_DOUBLE_EQ(rho("eventually (x >= 2.5)"), 0.5);      // max of x − 2.5
  EXPECT_DOUBLE_EQ(rho("always[1, 2] (x <= 2.5)"), 0.5);    // t ∈ {1, 2}: min(1.5, 0.5)
  EXPECT_DOUBLE_EQ(rho("eventually[3 s, 5 s] x <= 1"), 0.0);  // t ∈ {3, 4, 5}: max(−2, −1, 0)
  EXPECT_DOUBLE_EQ(rho("not x <= 2.5"), -2.5);
  EXPECT_DOUBLE_EQ(rho("x <= 2.5 and y >= 0.5"), 0.5);      // min(2.5, 0.5)
  EXPECT_DOUBLE_EQ(rho("x <= 2.5 or y >= 5"), 2.5);         // max(2.5, −4)
  EXPECT_DOUBLE_EQ(rho("|x - 1| <= 1.5"), 0.5);             // 1.5 − |0 − 1|
  EXPECT_DOUBLE_EQ(rho("2 * x + 1 >= y / 2"), 0.5);         // 1 − 0.5 at t = 0
  EXPECT_NEAR(rho("x <= 90 deg"), M_PI / 2, 1e-15);
  EXPECT_DOUBLE_EQ(rho("x <= 50 %"), 0.5);
  // a window beyond the run is vacuous: always → +inf, eventually → −inf
  EXPECT_EQ(rho("always[10, 20] x <= 0"), std::numeric_limits<double>::infinity());
  EXPECT_EQ(rho("eventually[10, 20] x <= 0"), -std::numeric_limits<double>::infinity());
}

TEST(Requirements, NestedFormulasAgainstHandComputedValues) {
  // eventually[0,2](x >= 2) at t = 0, 1, 2: max(−2, −1, 0) = 0, max(−1, 0, 1) = 1, max(0, 1, 0) = 1;
  // always[0,2] of those: 0.
  EXPECT_DOUBLE_EQ(rho("always[0, 2] eventually[0, 2] (x >= 2)"), 0.0);
  // always[0,1](x <= 2) at t = 0 … 5: min(2, 1) = 1, min(1, 0) = 0, min(0, −1) = −1, −1, 0, 1;
  // eventually over all t: 1 (at t = 0 or 5).
  EXPECT_DOUBLE_EQ(rho("eventually always[0, 1] (x <= 2)"), 1.0);
  // not and or with precedence: not binds tightest, and before or.
  EXPECT_DOUBLE_EQ(rho("not x >= 1 and y >= 0 or x >= 10"), 1.0);  // max(min(1, 1), −10)
  EXPECT_DOUBLE_EQ(rho("not (x >= 1 and y >= 0)"), 1.0);           // −min(−1, 1)
  // settle(x, 50 %, 4 s) ≡ eventually[0, 4] always (|x − final(x_ref)| <= 0.5·|final(x_ref) − x(0)|):
  // 0.5 − |x − 1| = −0.5, 0.5, −0.5, −1.5, −0.5, 0.5; always from t = 0 … 3: −1.5, from t = 4: −0.5.
  EXPECT_DOUBLE_EQ(rho("settle(x, 50 %, 4 s)"), -0.5);
  // by 5 s the last sample alone counts: 0.5 − 0 = 0.5.
  EXPECT_DOUBLE_EQ(rho("settle(x, 50 %, 5)"), 0.5);
}

// The sliding windows against a second method: brute-force minima and
// maxima over every window, on seeded random signals and windows, for
// eventually[a1, b1] always[a2, b2] (x <= c) at every start time.
TEST(Requirements, SlidingWindowsEqualBruteForce) {
  std::uint64_t state = 12345;
  auto uniform = [&] {  // xorshift64*, seeded: the same values every run
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return double((state * 2685821657736338717ULL) >> 11) / double(1ULL << 53);
  };
  for (int trial = 0; trial < 20; ++trial) {
    SignalTable<double> s;
    const int n = 50 + int(200 * uniform());
    double t = 0.0;
    for (int k = 0; k < n; ++k) {
      s.t.push_back(t);
      t += 0.01 + 0.05 * uniform();  // non-uniform steps
    }
    s.columns.assign(3, std::vector<double>(std::size_t(n), 1.0));
    for (auto& v : s.columns[0]) v = 2.0 * uniform() - 1.0;
    const double a1 = 2.0 * uniform(), b1 = a1 + 2.0 * uniform(), a2 = uniform(), b2 = a2 + 3.0 * uniform();
    const double c = 0.5 * uniform();
    auto window = [&](const std::vector<double>& in, double lo, double hi, bool take_min) {
      std::vector<double> out(in.size(), take_min ? INFINITY : -INFINITY);
      for (std::size_t k = 0; k < in.size(); ++k)
        for (std::size_t j = 0; j < in.size(); ++j)
          if (s.t[j] >= s.t[k] + lo - 1e-9 && s.t[j] <= s.t[k] + hi + 1e-9)
            out[k] = take_min ? std::min(out[k], in[j]) : std::max(out[k], in[j]);
      return out;
    };
    std::vector<double> pred(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) pred[std::size_t(k)] = c - s.columns[0][std::size_t(k)];
    const double brute = window(window(pred, a2, b2, true), a1, b1, false).front();
    char text[200];
    std::snprintf(text, sizeof text, "eventually[%.17g, %.17g] always[%.17g, %.17g] (x <= %.17g)", a1, b1, a2, b2, c);
    EXPECT_EQ(rho(text, s), brute) << text;
  }
}

// Soft-min of n values with temperature τ: −τ log Σ e^{−x_i/τ} lies in
// [min − τ log n, min] (the sum holds the minimum's term e^{−min/τ} and at
// most n terms no larger). One operator over n samples therefore errs by at
// most τ log n: the error is O(τ), rate 1 in τ. The pairwise form used here
// is the same function (log-sum-exp is associative), up to rounding.
TEST(Requirements, SmoothRobustnessConvergesLinearlyInTau) {
  SignalTable<double> s;
  const int n = 2001;
  for (int k = 0; k < n; ++k) {
    const double t = 0.005 * k;
    s.t.push_back(t);
  }
  s.columns.assign(3, {});
  for (double t : s.t) {
    s.columns[0].push_back(std::sin(1.3 * t) + 0.3 * std::cos(4.1 * t));
    s.columns[1].push_back(0.5 * std::cos(0.7 * t));
    s.columns[2].push_back(1.0);
  }
  Requirement r;
  FormulaError e;
  ASSERT_TRUE(Requirement::parse("always (x <= 1.4)", kNames, &r, &e));
  const double exact = r.robustness(s);
  double previous = std::numeric_limits<double>::infinity();
  for (double tau : {1e-1, 1e-2, 1e-3, 1e-4}) {
    const double err = exact - r.smooth_robustness(s, tau);
    EXPECT_GE(err, -1e-12) << tau;                        // soft-min is below the min
    EXPECT_LE(err, tau * std::log(double(n)) + 1e-12) << tau;  // and within τ log n
    EXPECT_LT(err, previous) << tau;
    previous = err;
  }
  // At τ = 1e-4 only the samples near the minimum contribute: the error is
  // about τ·log(number of samples within a few τ of the minimum).
  EXPECT_LT(previous, 1e-3);
}

// The gradient of the smooth robustness with respect to the signals (Jets)
// against central differences.
TEST(Requirements, SmoothRobustnessGradientMatchesCentralDifferences) {
  using J = ceres::Jet<double, 2>;
  Requirement r;
  FormulaError e;
  ASSERT_TRUE(Requirement::parse("always[0, 3] eventually[0, 1] (|x - y| <= 1.5) and settle(x, 10 %, 4)", kNames, &r,
                                 &e))
      << e.message;
  // x(t) = a·sin(t) + 1 − e^{−t}, y(t) = b·t/5 over 0 … 5 s; derivative in (a, b).
  auto signals = [](auto a, auto b) {
    using T = decltype(a);
    SignalTable<T> s;
    for (int k = 0; k <= 500; ++k) {
      const double t = 0.01 * k;
      s.t.push_back(t);
    }
    s.columns.assign(3, {});
    for (double t : s.t) {
      s.columns[0].push_back(a * std::sin(t) + T(1.0 - std::exp(-t)));
      s.columns[1].push_back(b * (t / 5.0));
      s.columns[2].push_back(T(1.0));
    }
    return s;
  };
  const double a = 0.3, b = 0.8, tau = 0.05;
  const J ja(a, 0), jb(b, 1);
  const J g = r.smooth_robustness(signals(ja, jb), tau);
  const double h = 1e-6;
  const double da = (r.smooth_robustness(signals(a + h, b), tau) - r.smooth_robustness(signals(a - h, b), tau)) / (2 * h);
  const double db = (r.smooth_robustness(signals(a, b + h), tau) - r.smooth_robustness(signals(a, b - h), tau)) / (2 * h);
  EXPECT_NEAR(g.a, r.smooth_robustness(signals(a, b), tau), 1e-14);
  EXPECT_NEAR(g.v[0], da, 1e-6 * (1 + std::abs(da)));
  EXPECT_NEAR(g.v[1], db, 1e-6 * (1 + std::abs(db)));
  EXPECT_GT(std::abs(g.v[0]) + std::abs(g.v[1]), 1e-3);  // the formula does depend on a and b
}

TEST(Requirements, HorizonAddsTheWindowsAlongThePath) {
  Requirement r;
  FormulaError e;
  ASSERT_TRUE(Requirement::parse("always[0, 3] eventually[1, 2] x <= 1", kNames, &r, &e));
  EXPECT_DOUBLE_EQ(r.horizon(), 5.0);
  ASSERT_TRUE(Requirement::parse("settle(x, 2 %, 8 s)", kNames, &r, &e));
  EXPECT_EQ(r.horizon(), std::numeric_limits<double>::infinity());
}

struct BadFormula {
  const char* text;
  std::size_t column;
  const char* message;
};

// The envelope signal of SPEC §11 over X × U: the smallest half-width-scaled
// distance to a side, over the constrained states and the inputs as applied
// and as commanded.
TEST(Requirements, EnvelopeMeasuresStatesAndInputs) {
  StateEnvelope env;
  env.lower[kPhi] = -1.0;
  env.upper[kPhi] = 1.0;
  env.input_lower[0] = 10.0;  // u_z ∈ [10, 20] N
  env.input_upper[0] = 20.0;
  Vec12<double> x = Vec12<double>::Zero();
  x(kPhi) = 0.5;
  x(kZ) = 1e6;  // z is not constrained (lower == upper)
  Vec4<double> u(19.0, 1e3, 0.0, 0.0);  // u_phi is not constrained either
  Vec4<double> cmd(15.0, -1e3, 0.0, 0.0);  // the commands, at U's centre in u_z
  EXPECT_DOUBLE_EQ(envelope_distance(x, u, cmd, env), 0.2);  // u_z: (5 − |19 − 15|)/5 beats φ's (1 − 0.5)/1
  u(0) = 21.0;
  EXPECT_DOUBLE_EQ(envelope_distance(x, u, cmd, env), -0.2);  // outside U
  u(0) = 15.0;
  x(kPhi) = -1.25;
  EXPECT_DOUBLE_EQ(envelope_distance(x, u, cmd, env), -0.25);  // outside X
  // A command outside U while the applied input is inside (a saturated or
  // lagging actuator) leaves the envelope: (5 − |22 − 15|)/5 = −0.4.
  x(kPhi) = 0.0;
  cmd(0) = 22.0;
  EXPECT_DOUBLE_EQ(envelope_distance(x, u, cmd, env), -0.4);
}

TEST(Requirements, ErrorsNameTheColumn) {
  const BadFormula cases[] = {
      {"always (z <= 1)", 9, "unknown signal 'z' (signals: x, y, x_ref)"},
      {"x <= ", 6, "unexpected end of the formula"},
      {"x = 1", 3, "expected a comparison"},
      {"always[2, 1] x <= 1", 8, "an interval [a, b] with b >= a"},
      {"always[-1, 1] x <= 1", 8, "must start at or after 0"},
      {"always[0 1] x <= 1", 10, "expected ',' between the interval's ends"},
      {"x <= 1 y", 8, "unexpected 'y' after the end of the formula"},
      {"settle(y, 2 %, 8)", 8, "unknown signal 'y_ref'"},
      {"|x - 1 <= 2", 8, "expected '|' closing the absolute value"},
  };
  for (const auto& c : cases) {
    Requirement r;
    FormulaError e;
    EXPECT_FALSE(Requirement::parse(c.text, kNames, &r, &e)) << c.text;
    EXPECT_EQ(e.column, c.column) << c.text << ": " << e.message;
    EXPECT_NE(e.message.find(c.message), std::string::npos) << c.text << ": " << e.message;
  }
}

}  // namespace
}  // namespace qcd
