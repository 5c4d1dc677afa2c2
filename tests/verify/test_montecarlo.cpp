// Clopper–Pearson intervals (verify/montecarlo.hpp) against closed forms and
// tabulated values: for k = 0 the upper end solves (1 − p)^n = α/2, for
// k = n the lower end p^n = α/2; the others are tabulated exact intervals
// (R's binom.test(k, n)$conf.int), each also solved here independently of
// Boost's inverse beta: P(X ≤ k | n, p) = α/2 for the upper end and
// P(X ≥ k | n, p) = α/2 for the lower, by bisection on the binomial sums;
// and the interval of k failures is the mirror of the interval of n − k.
#include <gtest/gtest.h>

#include <cmath>

#include "verify/montecarlo.hpp"

namespace qcd::verify {
namespace {

TEST(ClopperPearson, ClosedFormsAtZeroAndAllFailures) {
  for (long n : {1L, 10L, 37L, 1000L}) {
    const ProportionInterval none = clopper_pearson(0, n), all = clopper_pearson(n, n);
    EXPECT_EQ(none.lower, 0.0);
    EXPECT_NEAR(none.upper, 1.0 - std::pow(0.025, 1.0 / double(n)), 1e-12) << n;
    EXPECT_NEAR(all.lower, std::pow(0.025, 1.0 / double(n)), 1e-12) << n;
    EXPECT_EQ(all.upper, 1.0);
  }
}

TEST(ClopperPearson, TabulatedValues) {
  struct Row {
    long k, n;
    double lower, upper;
  };
  for (const Row& r : {Row{1, 10, 0.002528579, 0.445016117}, Row{5, 100, 0.01643188, 0.11283491},
                       Row{10, 20, 0.2719578, 0.7280422}, Row{3, 30, 0.02111714, 0.26528845}}) {
    const ProportionInterval p = clopper_pearson(r.k, r.n);
    EXPECT_NEAR(p.lower, r.lower, 1e-6 * r.lower) << r.k << "/" << r.n;
    EXPECT_NEAR(p.upper, r.upper, 1e-6 * r.upper) << r.k << "/" << r.n;
    // The same ends from the binomial sums themselves.
    const auto cdf = [&](long k, double q) {  // P(X ≤ k)
      double sum = 0.0, term = std::pow(1.0 - q, double(r.n));
      for (long i = 0; i <= k; ++i) {
        sum += term;
        term *= double(r.n - i) / double(i + 1) * q / (1.0 - q);
      }
      return sum;
    };
    const auto bisect = [](auto below) {  // the p in (0, 1) where below(p) changes from true to false
      double lo = 0.0, hi = 1.0;
      for (int it = 0; it < 200; ++it) (below(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
      return lo;
    };
    EXPECT_NEAR(p.upper, bisect([&](double q) { return cdf(r.k, q) > 0.025; }), 1e-10);
    EXPECT_NEAR(p.lower, bisect([&](double q) { return 1.0 - cdf(r.k - 1, q) < 0.025; }), 1e-10);
  }
}

TEST(ClopperPearson, MirrorAndCoverOfTheEstimate) {
  for (long n : {7L, 50L, 333L})
    for (long k = 0; k <= n; k += std::max(1L, n / 7)) {
      const ProportionInterval p = clopper_pearson(k, n), q = clopper_pearson(n - k, n);
      EXPECT_NEAR(p.lower, 1.0 - q.upper, 1e-12);
      EXPECT_NEAR(p.upper, 1.0 - q.lower, 1e-12);
      EXPECT_LE(p.lower, double(k) / double(n));
      EXPECT_GE(p.upper, double(k) / double(n));
    }
  const ProportionInterval empty = clopper_pearson(0, 0);
  EXPECT_EQ(empty.lower, 0.0);
  EXPECT_EQ(empty.upper, 1.0);
}

}  // namespace
}  // namespace qcd::verify
