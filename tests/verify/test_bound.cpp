// Worst-case bounds (issue 7): known answers for the periodic disturbance
// alone, soundness of the certified upper bound against random sampling,
// Ipopt against random sampling, the exact derivatives Ipopt gets against
// central differences, and the branch-and-bound on an unbounded function.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "verify/bound.hpp"
#include "verify/branch_and_bound.hpp"

namespace qcd::verify {
namespace {

const double kPi = std::numbers::pi;

// sup over [0, T] of g, independently of the code under test: a dense grid,
// then bisection on g' in the cells around the best grid point (g is smooth,
// its maximum is either at an end or a zero of g').
template <class G, class DG>
double dense_sup(G g, DG dg, double T) {
  const int n = 200000;
  int best = 0;
  double best_v = g(0.0);
  for (int i = 1; i <= n; ++i) {
    const double v = g(T * i / n);
    if (v > best_v) {
      best_v = v;
      best = i;
    }
  }
  for (int c : {best - 1, best}) {
    if (c < 0 || c >= n) continue;
    double a = T * c / n, b = T * (c + 1) / n;
    if (dg(a) > 0.0 && dg(b) < 0.0) {
      for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (a + b);
        (dg(m) > 0.0 ? a : b) = m;
      }
      best_v = std::max(best_v, g(0.5 * (a + b)));
    }
  }
  return best_v;
}

TEST(WorstCaseBound, PeriodicDisturbanceAloneMatchesDenseEvaluation) {
  const double T = 15.0;
  BoundProblem p = BoundProblem::with_nominal(paper_params(), T);  // only t free
  BoundOptions o;
  o.ipopt_starts = 4;
  const BoundSummary s = worst_case_bound(p, o);
  std::printf("%s", s.brief_report().c_str());
  ASSERT_EQ(s.channels.size(), 6u) << s.message;
  // d⁺ = sup |d| = max(sup d, sup −d); d = ext_i(t) + sin(2t) (SPEC §3).
  auto rot = [](double t) { return 7.0 + 2.0 * std::cos(2 * kPi * t / 3) + std::sin(2 * t); };
  auto drot = [](double t) { return -(4 * kPi / 3) * std::sin(2 * kPi * t / 3) + 2 * std::cos(2 * t); };
  auto yaw = [](double t) { return 5.0 + 2.0 * std::cos(kPi * t / 2) + std::sin(2 * t); };
  auto dyaw = [](double t) { return -kPi * std::sin(kPi * t / 2) + 2 * std::cos(2 * t); };
  auto tr = [](double t) { return 18.0 + 4.0 * std::cos(kPi * t / 6) + std::sin(2 * t); };
  auto dtr = [](double t) { return -(4 * kPi / 6) * std::sin(kPi * t / 6) + 2 * std::cos(2 * t); };
  auto trz = [](double t) { return 18.0 + 4.0 * std::cos(kPi * t / 6) - std::sin(2 * t); };  // −d_z
  auto dtrz = [](double t) { return -(4 * kPi / 6) * std::sin(kPi * t / 6) - 2 * std::cos(2 * t); };
  const double expected[6] = {dense_sup(rot, drot, T), dense_sup(rot, drot, T), dense_sup(yaw, dyaw, T),
                              dense_sup(trz, dtrz, T), dense_sup(tr, dtr, T),   dense_sup(tr, dtr, T)};
  for (const auto& c : s.channels) {
    const double e = expected[c.channel];
    SCOPED_TRACE(std::string(kChannelNames[c.channel]));
    EXPECT_LE(c.lower, e + 1e-12);
    EXPECT_GE(c.upper, e - 1e-12);
    EXPECT_LE(c.gap, 1e-3);
    EXPECT_TRUE(c.converged);
    // The witness is a point of the box where |d| attains the lower bound.
    EXPECT_GE(std::abs(lumped_value(p.model, c.channel, c.witness)), c.lower - 1e-9);
  }
}

/// The box of cases/bound/paper_box.yaml (test_bound_cli checks that the
/// file loads to this same problem), built here so that these tests need
/// only qcd::verify.
BoundProblem sampled_box() {
  const QuadParams n = paper_params();
  BoundProblem p = BoundProblem::with_nominal(n, 15.0);
  p.set(kVarNoise, 0.0, 1.0);
  p.set(kVarWind, 0.0, 3.0);
  p.set(kVarCw, 0.3, 0.3);
  p.set(kVarCwm, 0.01, 0.01);
  const double a = 35.0 * kPi / 180.0;
  for (int s : {kPhi, kTheta, kPsi}) p.set(BoundVar(state_var(s)), -a, a);
  for (int s : {kPhiDot, kThetaDot, kPsiDot}) p.set(BoundVar(state_var(s)), -5.0, 5.0);
  for (int s : {kZDot, kXDot, kYDot}) p.set(BoundVar(state_var(s)), -3.0, 3.0);
  p.set(BoundVar(input_var(kUz)), 0.0, 21.952);
  p.set(BoundVar(input_var(kUPhi)), -2.0, 2.0);
  p.set(BoundVar(input_var(kUTheta)), -2.0, 2.0);
  p.set(BoundVar(input_var(kUPsi)), -0.2, 0.2);
  p.set(kVarOmegaBar, -200.0, 200.0);
  p.set(kVarM, 0.8 * n.m, 1.2 * n.m);
  p.set(kVarJxx, 0.8 * n.Jxx, 1.2 * n.Jxx);
  p.set(kVarJyy, 0.8 * n.Jyy, 1.2 * n.Jyy);
  p.set(kVarJzz, 0.8 * n.Jzz, 1.2 * n.Jzz);
  p.set(kVarL, 0.95 * n.l, 1.05 * n.l);
  return p;
}

Coordinates<double> random_point(const BoundProblem& p, std::mt19937_64& rng) {
  Coordinates<double> z;
  for (int i = 0; i < kVarCount; ++i) z[i] = std::uniform_real_distribution<double>(p.lower[i], p.upper[i])(rng);
  for (int i = 0; i < kVarCount; ++i)
    if (p.lower[i] == p.upper[i]) z[i] = p.lower[i];
  return z;
}

class PaperBox : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    problem_ = new BoundProblem(sampled_box());
    BoundOptions o;
    o.seed = 7;
    summary_ = new BoundSummary(worst_case_bound(*problem_, o));
    std::printf("%s", summary_->brief_report().c_str());
  }
  static void TearDownTestSuite() {
    delete problem_;
    delete summary_;
  }
  static BoundProblem* problem_;
  static BoundSummary* summary_;
};
BoundProblem* PaperBox::problem_ = nullptr;
BoundSummary* PaperBox::summary_ = nullptr;

TEST_F(PaperBox, EveryChannelConvergesToTheGap) {
  ASSERT_EQ(summary_->channels.size(), 6u) << summary_->message;
  for (const auto& c : summary_->channels) {
    EXPECT_TRUE(c.converged) << kChannelNames[c.channel] << ": " << c.termination;
    EXPECT_LE(c.gap, 1e-3);
    EXPECT_LE(c.lower, c.upper);
  }
}

TEST_F(PaperBox, AMillionRandomPointsNeverExceedTheUpperBound) {
  std::mt19937_64 rng(2024);
  const long per_channel = 1000000 / 6 + 1;
  for (const auto& c : summary_->channels) {
    double worst = 0.0;
    for (long i = 0; i < per_channel; ++i)
      worst = std::max(worst, std::abs(lumped_value(problem_->model, c.channel, random_point(*problem_, rng))));
    EXPECT_LE(worst, c.upper) << kChannelNames[c.channel];
  }
}

TEST_F(PaperBox, IpoptBeatsRandomSampling) {
  std::mt19937_64 rng(99);
  for (const auto& c : summary_->channels) {
    double best_plus = -1e300, best_minus = -1e300;
    for (long i = 0; i < 100000 / 6 + 1; ++i) {
      const double d = lumped_value(problem_->model, c.channel, random_point(*problem_, rng));
      best_plus = std::max(best_plus, d);
      best_minus = std::max(best_minus, -d);
    }
    EXPECT_GE(c.plus.ipopt_best, best_plus - 1e-9) << kChannelNames[c.channel];
    EXPECT_GE(c.minus.ipopt_best, best_minus - 1e-9) << kChannelNames[c.channel];
  }
}

TEST_F(PaperBox, EveryIpoptSolveIsRecordedWithItsStatus) {
  int solves = 0;
  for (const auto& c : summary_->channels) solves += c.ipopt_solves;
  EXPECT_EQ(std::size_t(solves), summary_->ipopt.size());
  for (const auto& s : summary_->ipopt)
    EXPECT_TRUE(s.status == Ipopt::Solve_Succeeded || s.status == Ipopt::Solved_To_Acceptable_Level)
        << kChannelNames[s.channel] << " start " << s.start << " status " << int(s.status);
}

TEST(WorstCaseBound, PhasesOfThePeriodicTermsAreCoordinates) {
  // Over t ∈ [0, 1] and φ_ext ∈ [2, 3] the argument πt/6 + φ of the
  // translational cosine covers [2, 3 + π/6] ∋ π, so d_x = 18 + 4cos(·) lies
  // in [14, 18 + 4cos 2]: d⁺_x = 18 + 4cos 2 at t = 0, φ = 2 (with φ fixed at
  // 0 it would be 22). A_ae = 0 leaves the aerodynamic term out.
  BoundProblem p = BoundProblem::with_nominal(paper_params(), 1.0);
  p.set(kVarAAe, 0.0, 0.0);
  p.set(kVarExtPhase, 2.0, 3.0);
  p.channels = {kChX, kChPsi};
  BoundOptions o;
  o.ipopt_starts = 4;
  const BoundSummary s = worst_case_bound(p, o);
  ASSERT_EQ(s.channels.size(), 2u) << s.message;
  // ψ: 5 + 2cos(3ϑ) with 3ϑ ∈ [6, 9 + π/2] ∋ 2π: the cosine reaches 1, d⁺_ψ = 7.
  for (const auto& c : s.channels) {
    SCOPED_TRACE(std::string(kChannelNames[c.channel]));
    const double expected = c.channel == kChX ? 18.0 + 4.0 * std::cos(2.0) : 7.0;
    EXPECT_LE(c.lower, expected + 1e-12);
    EXPECT_GE(c.upper, expected - 1e-12);
    EXPECT_LE(c.gap, 1e-3);
    if (c.channel == kChX) {
      EXPECT_NEAR(c.witness[kVarExtPhase], 2.0, 1e-6);
    }
  }
}

TEST(WorstCaseBound, DerivativesMatchCentralDifferencesOnEveryChannel) {
  const BoundProblem p = sampled_box();
  std::mt19937_64 rng(31);
  for (int ch = 0; ch < kChannelCount; ++ch) {
    const std::vector<int> active = active_coordinates(p, Channel(ch));
    ASSERT_FALSE(active.empty());
    for (int trial = 0; trial < 20; ++trial) {
      const Coordinates<double> z = random_point(p, rng);
      double value;
      std::vector<double> g, h;
      lumped_derivatives(p.model, Channel(ch), -1, active, z, &value, &g, &h);
      EXPECT_NEAR(value, -lumped_value(p.model, Channel(ch), z), 1e-12 * (1 + std::abs(value)));
      const std::size_t n = active.size();
      for (std::size_t k = 0; k < n; ++k) {
        const int v = active[k];
        const double step = 1e-6 * std::max(1.0, p.upper[v] - p.lower[v]) * (v >= kVarM ? 0.01 : 1.0);
        Coordinates<double> zp = z, zm = z;
        zp[v] += step;
        zm[v] -= step;
        const double fd = -(lumped_value(p.model, Channel(ch), zp) - lumped_value(p.model, Channel(ch), zm)) / (2 * step);
        EXPECT_NEAR(g[k], fd, 1e-6 * (1 + std::abs(fd))) << kChannelNames[ch] << " d/d" << kVarNames[v];
        double vp, vm;
        std::vector<double> gp, gm;
        lumped_derivatives(p.model, Channel(ch), -1, active, zp, &vp, &gp, nullptr);
        lumped_derivatives(p.model, Channel(ch), -1, active, zm, &vm, &gm, nullptr);
        for (std::size_t j = 0; j < n; ++j) {
          const double hd = (gp[j] - gm[j]) / (2 * step);
          EXPECT_NEAR(h[j * n + k], hd, 1e-5 * (1 + std::abs(hd)))
              << kChannelNames[ch] << " d2/d" << kVarNames[active[j]] << "d" << kVarNames[v];
          EXPECT_NEAR(h[j * n + k], h[k * n + j], 1e-12 * (1 + std::abs(h[k * n + j])));  // symmetric
        }
      }
    }
  }
}

TEST(WorstCaseBound, ActiveCoordinatesFollowTheModelStructure) {
  const BoundProblem p = sampled_box();
  auto has = [](const std::vector<int>& a, int v) { return std::find(a.begin(), a.end(), v) != a.end(); };
  const auto psi = active_coordinates(p, kChPsi);
  EXPECT_TRUE(has(psi, state_var(kPhiDot)) && has(psi, state_var(kThetaDot)) && has(psi, input_var(kUPsi)));
  EXPECT_FALSE(has(psi, kVarM) || has(psi, kVarL) || has(psi, kVarOmegaBar) || has(psi, kVarWind));
  const auto z = active_coordinates(p, kChZ);
  EXPECT_TRUE(has(z, kVarM) && has(z, input_var(kUz)) && has(z, state_var(kPhi)) && has(z, state_var(kZDot)));
  EXPECT_FALSE(has(z, kVarJxx) || has(z, state_var(kPsi)) || has(z, kVarWind));
}

bool physical(const Coordinates<double>& z) {
  return inertia_box_feasibility({z[kVarJxx], z[kVarJyy], z[kVarJzz]}, {z[kVarJxx], z[kVarJyy], z[kVarJzz]}) !=
         Feasibility::none;
}

// SPEC §8 physical boxes: the paper box's inertias (±20 %) include vehicles
// with Jxx + Jyy < Jzz. On φ the gyroscopic coefficient (Jyy − Jzz)/Jxx
// reaches −1.81 there, but no rigid body has it below −1 (Jzz ≤ Jxx + Jyy):
// the bound over physical vehicles is smaller, its witness is physical, and
// no physical point exceeds it.
TEST(WorstCaseBound, OnlyPhysicalVehiclesCount) {
  const BoundProblem p = sampled_box();
  BoundOptions o;
  o.seed = 7;
  o.physical_only = false;
  const BoundSummary whole = worst_case_bound(p, o);
  o.physical_only = true;
  const BoundSummary phys = worst_case_bound(p, o);
  ASSERT_EQ(whole.channels.size(), phys.channels.size());
  std::mt19937_64 rng(11);
  for (std::size_t c = 0; c < phys.channels.size(); ++c) {
    const ChannelBound& a = whole.channels[c];
    const ChannelBound& b = phys.channels[c];
    SCOPED_TRACE(std::string(kChannelNames[b.channel]));
    EXPECT_LE(b.upper, a.upper * (1.0 + 1e-12));
    EXPECT_TRUE(physical(b.witness));
    double worst = 0.0;
    for (int i = 0; i < 100000;) {
      Coordinates<double> z = random_point(p, rng);
      // Push the inertias toward the triangle's edge Jzz = Jxx + Jyy, where φ and θ peak.
      if (i % 2 == 0) z[kVarJzz] = std::min(p.upper[kVarJzz], z[kVarJxx] + z[kVarJyy]);
      if (!physical(z)) continue;
      ++i;
      worst = std::max(worst, std::abs(lumped_value(p.model, b.channel, z)));
    }
    EXPECT_LE(worst, b.upper);
    if (b.channel == kChPhi || b.channel == kChTheta) {
      EXPECT_LT(b.upper, a.upper - 10.0);  // the impossible vehicles held the whole-box maximum
      EXPECT_FALSE(physical(a.witness));
    }
  }
}

TEST(WorstCaseBound, ABoxWithoutPhysicalVehiclesIsInvalid) {
  BoundProblem p = BoundProblem::with_nominal(paper_params(), 10.0);
  p.set(kVarJzz, 0.5, 0.6);  // far above Jxx + Jyy
  const BoundSummary s = worst_case_bound(p, BoundOptions{});
  EXPECT_TRUE(s.channels.empty());
  EXPECT_NE(s.message.find("holds no physical vehicle"), std::string::npos) << s.message;
}

TEST(WorstCaseBound, InvalidProblemIsAReportedResult) {
  BoundProblem p = BoundProblem::with_nominal(paper_params(), 10.0);
  p.set(kVarM, 1.2, 1.0);  // inverted
  const BoundSummary s = worst_case_bound(p, BoundOptions{});
  EXPECT_TRUE(s.channels.empty());
  EXPECT_NE(s.message.find("m: empty box"), std::string::npos) << s.message;
}

TEST(WorstCaseBound, IncumbentAndDecisionThresholdStopEarly) {
  // With a threshold far above d⁺ the upper bound proves it quickly;
  // the result stays a valid bracket.
  const BoundProblem p = sampled_box();
  BoundOptions o;
  o.decide_at.fill(1e4);
  BoundProblem one = p;
  one.channels = {kChPhi};
  const BoundSummary s = worst_case_bound(one, o);
  ASSERT_EQ(s.channels.size(), 1u);
  EXPECT_EQ(s.channels[0].termination, "decided");
  EXPECT_LT(s.channels[0].upper, 1e4);
}

// 1/x over [−1, 1]: the enclosure is unbounded; the search reports +inf.
class Reciprocal final : public BoxObjective {
 public:
  int dimension() const override { return 1; }
  void enclose(const std::vector<Interval>& box, Interval* value, std::vector<Interval>* gradient) const override {
    *value = Interval(1.0) / box[0];
    gradient->assign(1, -Interval(1.0) / (box[0] * box[0]));
  }
  Interval enclose_point(const std::vector<double>& z) const override { return Interval(1.0) / Interval(z[0]); }
};

TEST(BranchAndBound, ZeroDivisorGivesAnUnboundedResultNotACrash) {
  Reciprocal f;
  BranchAndBound bnb(f, {Interval(-1.0, 1.0)});
  bnb.run(2000);
  EXPECT_TRUE(std::isinf(bnb.upper()));
  EXPECT_GT(bnb.lower(), 1.0);  // points near 0+ were found
}

TEST(BranchAndBound, MaximumOfAConcaveFunctionIsBracketed) {
  // f(x, y) = −(x − 0.3)² − 2(y + 0.1)² + 1 on [−1, 1]²: max 1 at (0.3, −0.1).
  class Bowl final : public BoxObjective {
   public:
    int dimension() const override { return 2; }
    void enclose(const std::vector<Interval>& b, Interval* v, std::vector<Interval>* g) const override {
      const Interval dx = b[0] - Interval(0.3), dy = b[1] + Interval(0.1);
      *v = Interval(1.0) - square(dx) - Interval(2.0) * square(dy);
      *g = {Interval(-2.0) * dx, Interval(-4.0) * dy};
    }
    Interval enclose_point(const std::vector<double>& z) const override {
      const Interval dx = Interval(z[0]) - Interval(0.3), dy = Interval(z[1]) + Interval(0.1);
      return Interval(1.0) - square(dx) - Interval(2.0) * square(dy);
    }
  } f;
  BranchAndBound bnb(f, {Interval(-1.0, 1.0), Interval(-1.0, 1.0)});
  while (!bnb.exhausted() && bnb.upper() - bnb.lower() > 1e-9) bnb.run(100);
  EXPECT_LE(bnb.lower(), 1.0);
  EXPECT_GE(bnb.upper(), 1.0);
  EXPECT_LT(bnb.upper() - bnb.lower(), 1e-9);
}

}  // namespace
}  // namespace qcd::verify
