// Certification of SPEC §8 over parameter boxes (issue 8): cases whose answer
// is known by hand, re-evaluation of every witness in double, dense sampling
// of every `holds` box, and the bisection margin against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <random>

#include "verify/certify.hpp"

namespace qcd::verify {
namespace {

/// The seed's vehicle, t ∈ [0, 15], u_φ, u_θ ∈ [−2, 2] N, u_ψ ∈ [−0.2, 0.2] N·m,
/// the seed's disturbance amplitudes (s_en = A_ae = 1, noise ∈ [0, 1]).
CertifyOptions attitude_options() {
  CertifyOptions o;
  o.envelope = BoundProblem::with_nominal(paper_params(), 15.0);
  o.envelope.set(BoundVar(input_var(kUPhi)), -2.0, 2.0);
  o.envelope.set(BoundVar(input_var(kUTheta)), -2.0, 2.0);
  o.envelope.set(BoundVar(input_var(kUPsi)), -0.2, 0.2);
  o.envelope.set(kVarNoise, 0.0, 1.0);
  o.channels = {kChPhi, kChTheta, kChPsi};
  // Seed Table 2 (cases/paper/table2_gains.csv).
  o.gains[kChPhi] = {1.0, 19.0, 0.33};
  o.gains[kChTheta] = {1.0, 19.0, 0.33};
  o.gains[kChPsi] = {3.0, 20.0, 0.13};
  o.box = scaled_box(o.nominal(), {}, 0.0);
  o.bound.ipopt_starts = 2;
  o.bound.relative_gap = 1e-3;
  o.bound.time_limit = 20.0;
  return o;
}

double relative_gap_of(double lower, double upper) { return (upper - lower) / std::abs(lower); }

/// Every violated witness re-evaluated in double violates; it lies in its box.
void expect_witnesses_violate(const CertifyOptions& o, const Certificate& c) {
  for (const CertBox& b : c.boxes) {
    if (b.label != Label::violated) continue;
    ASSERT_FALSE(b.witnesses.empty());
    for (const Witness& w : b.witnesses) {
      EXPECT_TRUE(b.box.contains(w.point));
      const CertGains& g = o.gains[w.channel];
      if (w.inequality == "lambda") {
        EXPECT_LE(g.lambda, 1.0 / (channel_beta(w.channel, w.point) * g.kd));
      } else if (w.inequality == "k") {
        // The (t, x, u, p) point uses the witness's parameters and lies in the envelope.
        EXPECT_EQ(w.coordinates[kVarM], w.point[kPM]);
        EXPECT_EQ(w.coordinates[kVarJxx], w.point[kPJxx]);
        EXPECT_EQ(w.coordinates[kVarL], w.point[kPL]);
        EXPECT_LE(w.coordinates[kVarNoise], w.point[kPASn]);
        for (int v = 0; v < kVarCount; ++v) {
          if (v >= kVarM || v == kVarNoise || v == kVarWind) continue;
          EXPECT_GE(w.coordinates[v], o.envelope.lower[v]);
          EXPECT_LE(w.coordinates[v], o.envelope.upper[v]);
        }
        const double d = std::abs(lumped_value(o.envelope.model, w.channel, w.coordinates));
        EXPECT_GE(d, g.k * channel_beta(w.channel, w.point));
      }
    }
  }
}

/// Every holds box sampled at n points of (t, x, u, p): λ > 1/(βkd) and |d_i| < kβ.
void expect_holds_sampled(const CertifyOptions& o, const Certificate& c, int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int sampled = 0;
  for (const CertBox& b : c.boxes) {
    if (b.label != Label::holds) continue;
    for (int s = 0; s < n; ++s) {
      ParamPoint p;
      for (int j = 0; j < kParamCount; ++j) p[j] = b.box.lower[j] + u(rng) * (b.box.upper[j] - b.box.lower[j]);
      Coordinates<double> z;
      for (int v = 0; v < kVarCount; ++v) z[v] = o.envelope.lower[v] + u(rng) * (o.envelope.upper[v] - o.envelope.lower[v]);
      z[kVarM] = p[kPM];
      z[kVarJxx] = p[kPJxx];
      z[kVarJyy] = p[kPJyy];
      z[kVarJzz] = p[kPJzz];
      z[kVarL] = p[kPL];
      z[kVarJr] = p[kPJr];
      z[kVarSEn] = p[kPSEn];
      z[kVarAAe] = p[kPAAe];
      z[kVarNoise] = u(rng) * p[kPASn];
      z[kVarWind] = u(rng) * p[kPWind];
      for (Channel ch : o.channels) {
        const CertGains& g = o.gains[ch];
        const double beta = channel_beta(ch, p);
        if (o.seed_form) {
          ASSERT_GT(g.lambda, 1.0 / (beta * g.kd)) << kChannelNames[ch];
        }
        ASSERT_LT(std::abs(lumped_value(o.envelope.model, ch, z)), g.k * beta) << kChannelNames[ch];
      }
      ++sampled;
    }
  }
  EXPECT_GT(sampled, 0);
}

/// The paper box's (t, x, u) envelope (cases/bound/paper_box.yaml) with wind,
/// and a box of every parameter that enters d_i.
CertifyOptions paper_box_options() {
  CertifyOptions o;
  o.envelope = BoundProblem::with_nominal(paper_params(), 15.0);
  BoundProblem& e = o.envelope;
  const double a = 35.0 * M_PI / 180.0;
  for (int s : {kPhi, kTheta, kPsi}) e.set(BoundVar(state_var(s)), -a, a);
  for (int s : {kPhiDot, kThetaDot, kPsiDot}) e.set(BoundVar(state_var(s)), -5.0, 5.0);
  for (int s : {kZDot, kXDot, kYDot}) e.set(BoundVar(state_var(s)), -3.0, 3.0);
  e.set(BoundVar(input_var(kUz)), 0.0, 21.952);
  e.set(BoundVar(input_var(kUPhi)), -2.0, 2.0);
  e.set(BoundVar(input_var(kUTheta)), -2.0, 2.0);
  e.set(BoundVar(input_var(kUPsi)), -0.2, 0.2);
  e.set(kVarOmegaBar, -200.0, 200.0);
  e.set(kVarCw, 0.3, 0.3);
  e.set(kVarCwm, 0.01, 0.01);
  e.set(kVarNoise, 0.0, 1.0);
  e.set(kVarWind, 0.0, 3.0);
  const ParamPoint nom = o.nominal();
  o.box = scaled_box(nom, {kPM, kPJxx, kPJyy, kPJzz}, 0.2);
  const ParamBox lb = scaled_box(nom, {kPL}, 0.05);
  o.box.lower[kPL] = lb.lower[kPL];
  o.box.upper[kPL] = lb.upper[kPL];
  o.box.lower[kPSEn] = 0.1;
  o.box.upper[kPSEn] = 1.0;
  o.box.lower[kPASn] = 0.0;  // A_sn ∈ [0, 1], gust peak ∈ [1, 3]
  o.box.lower[kPWind] = 1.0;
  o.bound.relative_gap = 1e-3;
  return o;
}

// Premise (a) of the vertex argument (verify/certify.cpp): for fixed
// (t, x, u), d_i is affine in each parameter q, or in 1/q where the proof
// says so. Checked at 200 random points of the paper box for every channel
// and parameter: the value at an interior point of the (transformed) segment
// equals the linear interpolation of the end values.
TEST(CertifyVertices, LumpedDisturbanceIsAffineInEachParameterOrItsReciprocal) {
  const CertifyOptions o = paper_box_options();
  const LumpedModel& model = o.envelope.model;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int params[] = {kPM, kPJxx, kPJyy, kPJzz, kPL, kPJr, kPSEn, kPAAe};
  const int vars[] = {kVarM, kVarJxx, kVarJyy, kVarJzz, kVarL, kVarJr, kVarSEn, kVarAAe};
  auto reciprocal = [](Channel ch, int q) {
    return (q == kPM && (ch == kChZ || ch == kChX || ch == kChY)) || (q == kPJxx && ch == kChPhi) ||
           (q == kPJyy && ch == kChTheta) || (q == kPJzz && ch == kChPsi);
  };
  double worst_wrong = 0.0;  // the same check with the transform the proof rules out
  for (int n = 0; n < 200; ++n) {
    Coordinates<double> z;
    for (int v = 0; v < kVarCount; ++v) z[v] = o.envelope.lower[v] + u(rng) * (o.envelope.upper[v] - o.envelope.lower[v]);
    for (int k = 0; k < 8; ++k) {
      const double lo = params[k] == kPJr ? 0.5 * paper_params().Jr + 1e-9 : o.box.lower[params[k]];
      const double hi = params[k] == kPJr ? 2.0 * paper_params().Jr + 2e-9 : o.box.upper[params[k]];
      z[vars[k]] = lo + u(rng) * (hi - lo);
    }
    for (Channel ch : {kChPhi, kChTheta, kChPsi, kChZ, kChX, kChY}) {
      for (int k = 0; k < 8; ++k) {
        const double lo = params[k] == kPJr ? 0.5 * paper_params().Jr : o.box.lower[params[k]];
        const double hi = params[k] == kPJr ? 2.0 * paper_params().Jr : o.box.upper[params[k]];
        for (bool rec : {reciprocal(ch, params[k]), !reciprocal(ch, params[k])}) {
          const double r0 = rec ? 1.0 / lo : lo, r1 = rec ? 1.0 / hi : hi, rm = 0.3 * r0 + 0.7 * r1;
          auto at = [&](double r) {
            Coordinates<double> y = z;
            y[vars[k]] = rec ? 1.0 / r : r;
            return lumped_value(model, ch, y);
          };
          const double d0 = at(r0), d1 = at(r1), dm = at(rm);
          const double residual = std::abs(dm - (0.3 * d0 + 0.7 * d1)) / (1.0 + std::abs(d0) + std::abs(d1));
          if (rec == reciprocal(ch, params[k])) {
            ASSERT_LT(residual, 1e-12) << kChannelNames[ch] << " " << kParamNames[params[k]] << (rec ? " (1/q)" : " (q)");
          } else {
            worst_wrong = std::max(worst_wrong, residual);
          }
        }
      }
    }
  }
  // The check has teeth: φ is not affine in Jxx itself, nor z in m.
  EXPECT_GT(worst_wrong, 1e-3);
}

// The vertex-assembled d⁺ (dplus_on_box) against worst_case_bound over the
// whole box with the parameters as branch-and-bound coordinates: both are
// rigorous brackets of the same supremum, so they overlap, and both are
// within the 1e-3 gap. Every sampled point of (t, x, u, p) stays below.
TEST(CertifyVertices, VertexBracketAgreesWithTheFullBoxBound) {
  const CertifyOptions o = paper_box_options();
  BoundProblem full = o.envelope;
  for (auto [j, v] : {std::pair{kPM, kVarM}, {kPJxx, kVarJxx}, {kPJyy, kVarJyy}, {kPJzz, kVarJzz}, {kPL, kVarL},
                      {kPSEn, kVarSEn}})
    full.set(BoundVar(v), o.box.lower[j], o.box.upper[j]);
  full.set(kVarNoise, 0.0, o.box.upper[kPASn]);
  full.set(kVarWind, 0.0, o.box.upper[kPWind]);
  BoundOptions bo;
  bo.ipopt_starts = 2;
  bo.relative_gap = 1e-3;
  bo.physical_only = false;  // the vertex argument bounds the whole box, impossible vehicles included
  const BoundSummary s = worst_case_bound(full, bo);
  ASSERT_EQ(s.channels.size(), 6u) << s.message;
  DplusCache cache;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const ChannelBound& cb : s.channels) {
    const DplusBracket vb = dplus_on_box(o, cb.channel, o.box, cache);
    SCOPED_TRACE(std::string(kChannelNames[cb.channel]));
    EXPECT_LE(vb.lower, vb.upper);
    EXPECT_LE(vb.lower, cb.upper);
    EXPECT_LE(cb.lower, vb.upper);
    EXPECT_LE(relative_gap_of(vb.lower, vb.upper), 1e-3);
    EXPECT_NEAR(vb.upper, cb.upper, 2e-3 * cb.upper);
    // The witness lies in the box and attains the lower end.
    EXPECT_TRUE(o.box.contains(vb.point));
    EXPECT_GE(std::abs(lumped_value(o.envelope.model, cb.channel, vb.witness)), vb.lower * (1.0 - 1e-12));
    for (int n = 0; n < 20000; ++n) {
      Coordinates<double> z;
      for (int v = 0; v < kVarCount; ++v) z[v] = full.lower[v] + u(rng) * (full.upper[v] - full.lower[v]);
      ASSERT_LE(std::abs(lumped_value(o.envelope.model, cb.channel, z)), vb.upper);
    }
  }
  EXPECT_GT(cache.entries(), 0);
}

TEST(Certify, SeedGainsHoldWithMarginOnAttitudeChannels) {
  CertifyOptions o = attitude_options();
  const ParamPoint nom = o.nominal();
  o.box = scaled_box(nom, {kPJxx, kPJyy, kPJzz}, 0.1);
  const ParamBox lbox = scaled_box(nom, {kPL}, 0.05);
  o.box.lower[kPL] = lbox.lower[kPL];
  o.box.upper[kPL] = lbox.upper[kPL];
  const Certificate c = certify(o);
  ASSERT_EQ(c.message, "ok");
  EXPECT_EQ(c.verdict, Label::holds);
  EXPECT_DOUBLE_EQ(c.volume[2][0], 1.0);
  // By hand: the largest 1/(βkd) on the box is Jxx(1.1)/(l(0.95)·kd) = 0.1808 < λ = 1.
  const ChannelCheck& phi = c.boxes.front().channels[0];
  EXPECT_NEAR(phi.lambda.rhs, 0.0119 * 1.1 / (0.23 * 0.95 * 0.33), 1e-12);
  // d⁺_φ ≤ 10 (periodic) + 1 (noise) + 2·max|l/Jxx − l̂/Ĵxx| (mismatch on |u_φ| ≤ 2).
  const double dbeta = std::max(0.23 * 1.05 / (0.0119 * 0.9) - 0.23 / 0.0119, 0.23 / 0.0119 - 0.23 * 0.95 / (0.0119 * 1.1));
  EXPECT_LE(phi.dplus_upper, 11.0 + 2.0 * dbeta + 1e-9);
  EXPECT_GE(phi.dplus_lower, 9.0);  // d_φ(t = 0) = 7 + 2 + 0 with zero noise and input
  expect_holds_sampled(o, c, 10000);
}

TEST(Certify, TooSmallSwitchingGainIsViolatedWithAWitness) {
  CertifyOptions o = attitude_options();
  o.channels = {kChPhi};
  o.gains[kChPhi].k = 0.1;  // kβ ≤ 0.1·l/Jxx·(1.05/0.9) ≈ 2.3, far below d⁺_φ ≥ 9
  o.box = scaled_box(o.nominal(), {kPJxx, kPL}, 0.1);
  o.width_limit = 0.25;
  const Certificate c = certify(o);
  EXPECT_EQ(c.verdict, Label::violated);
  EXPECT_DOUBLE_EQ(c.volume[2][1], 1.0);
  bool any_k = false;
  for (const CertBox& b : c.boxes)
    for (const Witness& w : b.witnesses) any_k = any_k || w.inequality == "k";
  EXPECT_TRUE(any_k);
  // Fails everywhere (kβ_max ≤ min |d| at each box's witness (t, x, u)):
  // every leaf is proved violated on its whole box.
  for (const CertBox& b : c.boxes) EXPECT_TRUE(b.wholly_violated);
  expect_witnesses_violate(o, c);
}

TEST(Certify, PavingConvergesToTheLambdaBoundary) {
  CertifyOptions o = attitude_options();
  o.channels = {kChPhi};
  o.energy_form = false;
  const ParamPoint nom = o.nominal();
  const double j_star = nom[kPJxx] * (1.0 + 0.0731);  // boundary λ·kd·β = 1 at Jxx = j_star
  o.gains[kChPhi].lambda = j_star / (nom[kPL] * 0.33);
  o.box = scaled_box(nom, {kPJxx}, 0.2);
  double previous = -1.0;
  for (double w : {1.0 / 8, 1.0 / 16, 1.0 / 32, 1.0 / 64, 1.0 / 128}) {
    o.width_limit = w;
    const Certificate c = certify(o);
    EXPECT_EQ(c.verdict, Label::violated);
    expect_witnesses_violate(o, c);
    expect_holds_sampled(o, c, 200);
    bool boundary_covered = false;
    for (const CertBox& b : c.boxes) {
      if (b.label == Label::holds) {
        EXPECT_LT(b.box.upper[kPJxx], j_star);
      }
      if (b.wholly_violated) {
        EXPECT_GE(b.box.lower[kPJxx], j_star);
      }
      if (!b.wholly_violated && b.label != Label::holds)
        boundary_covered = boundary_covered || (b.box.lower[kPJxx] <= j_star && j_star <= b.box.upper[kPJxx]);
    }
    EXPECT_TRUE(boundary_covered);
    EXPECT_GT(c.volume_unresolved, 0.0);
    EXPECT_LE(c.volume_unresolved, w * (1.0 + 1e-9));
    // Halving the width limit at least halves the unresolved volume (dyadic
    // splits: exact up to the rounding of the volume products).
    if (previous > 0.0) {
      EXPECT_GE(previous / c.volume_unresolved, 2.0 * (1.0 - 1e-12)) << "w = " << w;
    }
    previous = c.volume_unresolved;
  }
}

TEST(Certify, BisectionMarginMatchesTheClosedForm) {
  CertifyOptions o = attitude_options();
  o.channels = {kChPhi};
  o.energy_form = false;
  const ParamPoint nom = o.nominal();
  const double kd = 0.33, r = 1.137;  // λ·l·kd/Jxx at nominal
  o.gains[kChPhi] = {r * nom[kPJxx] / (nom[kPL] * kd), 19.0, kd};
  const double tol = 1e-4;
  // Only Jxx: Jxx(1+δ) < λ l kd  ⇒  δ* = r − 1.
  const MarginResult mj = certify_margin(o, {kPJxx}, 0.5, tol);
  EXPECT_LE(mj.delta, r - 1.0);
  EXPECT_GE(mj.delta, r - 1.0 - tol);
  EXPECT_FALSE(mj.saturated);
  // Only l: l(1−δ) > Jxx/(λ kd)  ⇒  δ* = 1 − 1/r.
  const MarginResult ml = certify_margin(o, {kPL}, 0.5, tol);
  EXPECT_LE(ml.delta, 1.0 - 1.0 / r);
  EXPECT_GE(ml.delta, 1.0 - 1.0 / r - tol);
  // Together: (1+δ)/(1−δ) < r  ⇒  δ* = (r − 1)/(r + 1).
  const MarginResult ma = certify_margin(o, {kPJxx, kPL}, 0.5, tol);
  EXPECT_LE(ma.delta, (r - 1.0) / (r + 1.0));
  EXPECT_GE(ma.delta, (r - 1.0) / (r + 1.0) - tol);
  // Mass does not enter φ: the margin saturates at δ_max.
  const MarginResult mm = certify_margin(o, {kPM}, 0.5, tol);
  EXPECT_TRUE(mm.saturated);
}

TEST(Certify, FalsificationPointsAreCornersThenLowDiscrepancyInsideTheBox) {
  const ParamPoint nom = attitude_options().nominal();
  const ParamBox b = scaled_box(nom, {kPM, kPJxx, kPSEn}, 0.2);
  const auto pts = falsification_points(b, 16, 3);
  ASSERT_EQ(pts.size(), 8u + 16u);
  for (const auto& p : pts) EXPECT_TRUE(b.contains(p));
  for (std::size_t i = 0; i < 8; ++i)
    for (int j : {kPM, kPJxx, kPSEn}) EXPECT_TRUE(pts[i][j] == b.lower[j] || pts[i][j] == b.upper[j]);
  // Low discrepancy: each half of each free dimension holds 8 ± 3 of the 16 points.
  for (int j : {kPM, kPJxx, kPSEn}) {
    int low = 0;
    for (std::size_t i = 8; i < pts.size(); ++i) low += pts[i][j] < nom[j];
    EXPECT_NEAR(low, 8, 3);
  }
  EXPECT_EQ(falsification_points(b, 16, 3), pts);  // seeded: reproducible
}

// The deterministic budget stops the paving at exactly max_boxes boxes, the
// same boxes every time; the wall-clock limit is only a safety net that marks
// the result partial (here it fires before the first box).
TEST(Certify, BoxBudgetIsDeterministicAndTheTimeLimitOnlyMarksPartial) {
  CertifyOptions o = paper_box_options();
  o.channels = {kChZ, kChX};
  o.gains[kChZ] = {2.0, 20.0, 0.11};
  o.gains[kChX] = {2.0, 20.0, 0.66};
  o.width_limit = 1.0 / 16;
  o.max_boxes = 40;
  const Certificate a = certify(o), b = certify(o);
  EXPECT_TRUE(a.partial);
  EXPECT_FALSE(a.timed_out);
  EXPECT_EQ(a.boxes_examined, 40);
  EXPECT_EQ(a.message, "stopped at the box budget (max_boxes) with boxes left");
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (std::size_t i = 0; i < a.boxes.size(); ++i) {
    EXPECT_EQ(a.boxes[i].box.lower, b.boxes[i].box.lower);
    EXPECT_EQ(a.boxes[i].box.upper, b.boxes[i].box.upper);
    EXPECT_EQ(a.boxes[i].label, b.boxes[i].label);
  }
  EXPECT_EQ(a.volume, b.volume);
  o.time_limit = 1e-9;
  const Certificate t = certify(o);
  EXPECT_TRUE(t.partial);
  EXPECT_TRUE(t.timed_out);
  EXPECT_EQ(t.verdict, Label::undecided);
  EXPECT_NE(t.message.find("time_limit"), std::string::npos) << t.message;
}

// The paving checks a level of boxes at a time in breadth-first order: in
// one process each channel's boxes in turn on its own thread, under MPI (and
// with check_ahead) every box ahead of its turn, then kept or made again.
// Against the paving as a queue of single boxes (check_box one box after the
// other, children at the back, one cache), written out here: the same leaves
// in the same order with the same brackets, bit for bit, and the same
// counters, for 1 and 3 threads both ways — with six channels, a box budget
// that ends inside a level, a box with no inertia range (every leaf
// physical, so the reference needs no feasibility rule), and k_x, k_y = 30,
// for which a check refines a sub-search in the middle of a level (box 256,
// z) and makes the next box's check made ahead stale (found by printing
// them once).
TEST(Certify, ChannelsSideBySideGiveTheOneBoxAtATimePaving) {
  CertifyOptions o = paper_box_options();
  const ParamPoint nom = o.nominal();
  for (int j : {kPJxx, kPJyy, kPJzz}) o.box.lower[j] = o.box.upper[j] = nom[j];
  o.channels = {kChPhi, kChTheta, kChPsi, kChZ, kChX, kChY};
  o.gains[kChPhi] = {1.0, 19.0, 0.33};
  o.gains[kChTheta] = {1.0, 19.0, 0.33};
  o.gains[kChPsi] = {3.0, 20.0, 0.13};
  o.gains[kChZ] = {2.0, 20.0, 0.11};
  o.gains[kChX] = {2.0, 30.0, 0.66};
  o.gains[kChY] = {2.0, 30.0, 0.66};
  o.width_limit = 1.0 / 32;
  o.max_boxes = 1000;

  // The reference: one queue, one box at a time.
  struct Item {
    ParamBox box;
    std::vector<std::array<bool, 2>> proved;
  };
  DplusCache cache;
  std::deque<Item> queue{{o.box, std::vector<std::array<bool, 2>>(o.channels.size(), {false, false})}};
  std::vector<CertBox> leaves;
  long examined = 0;
  while (!queue.empty() && examined < o.max_boxes) {
    Item item = queue.front();
    queue.pop_front();
    ASSERT_EQ(inertia_feasibility(item.box), Feasibility::whole);
    CertBox b = check_box(o, item.box, item.proved, cache);
    ++examined;
    int split = -1;
    double widest = 0.0;
    for (int j = 0; j < kParamCount; ++j) {
      if (j == kPKf || !(o.box.upper[j] > o.box.lower[j])) continue;
      const double w = (item.box.upper[j] - item.box.lower[j]) / (o.box.upper[j] - o.box.lower[j]);
      if (w > widest) {
        widest = w;
        split = j;
      }
    }
    if (b.unresolved(o.seed_form, o.energy_form) && split >= 0 && widest > o.width_limit * (1.0 + 1e-9)) {
      Item lo = item, hi = item;
      for (std::size_t j = 0; j < b.channels.size(); ++j)
        lo.proved[j] = hi.proved[j] = {b.channels[j].lambda.label == Label::holds, b.channels[j].k.label == Label::holds};
      const double mid = 0.5 * (item.box.lower[split] + item.box.upper[split]);
      lo.box.upper[split] = mid;
      hi.box.lower[split] = mid;
      queue.push_back(lo);
      queue.push_back(hi);
    } else {
      leaves.push_back(b);
    }
  }
  ASSERT_FALSE(queue.empty());  // the budget ends the paving with boxes waiting
  for (const Item& item : queue) {
    CertBox b;
    b.box = item.box;
    leaves.push_back(b);
  }
  for (const auto& [threads, ahead] : {std::pair{1, false}, {3, false}, {1, true}, {3, true}}) {
    SCOPED_TRACE(std::to_string(threads) + (ahead ? " threads, checked ahead" : " threads, in turn"));
    o.threads = threads;
    o.check_ahead = ahead;
    const Certificate c = certify(o);
    EXPECT_EQ(c.boxes_examined, o.max_boxes);
    EXPECT_TRUE(c.partial);
    EXPECT_EQ(c.bound_calls, cache.checks());
    EXPECT_EQ(c.bound_entries, cache.entries());
    EXPECT_EQ(c.bound_boxes, cache.boxes());
    ASSERT_EQ(c.boxes.size(), leaves.size());
    int violated = 0, holds = 0;
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      const CertBox &a = c.boxes[i], &r = leaves[i];
      EXPECT_EQ(a.box.lower, r.box.lower) << i;
      EXPECT_EQ(a.box.upper, r.box.upper) << i;
      EXPECT_EQ(a.label, r.label) << i;
      ASSERT_EQ(a.channels.size(), r.channels.size());
      for (std::size_t j = 0; j < a.channels.size(); ++j) {
        // Bit for bit (NaN where no bracket was needed).
        EXPECT_EQ(std::memcmp(&a.channels[j].dplus_lower, &r.channels[j].dplus_lower, sizeof(double)), 0) << i;
        EXPECT_EQ(std::memcmp(&a.channels[j].dplus_upper, &r.channels[j].dplus_upper, sizeof(double)), 0) << i;
        EXPECT_EQ(a.channels[j].k.label, r.channels[j].k.label);
      }
      ASSERT_EQ(a.witnesses.size(), r.witnesses.size());
      for (std::size_t k = 0; k < a.witnesses.size(); ++k) EXPECT_EQ(a.witnesses[k].coordinates, r.witnesses[k].coordinates);
      violated += a.label == Label::violated;
      holds += a.label == Label::holds;
    }
    EXPECT_GT(violated, 0);  // a paving with both labels, not a trivial one
    EXPECT_GT(holds + violated, 10);
  }
}

// SPEC §8: P holds only physical vehicles. With Jzz ∈ [0.0223, 0.03] and
// Jxx = Jyy = 0.0119 (Jxx + Jyy = 0.0238) the part Jzz > 0.0238, 0.805 of
// the box, is no vehicle. The seed-form λ condition of ψ, λ > Jzz/kd, is set
// to fail above Jzz = 0.026, so the paving splits along Jzz: its leaves above
// 0.0238 are `infeasible` (a lower bound on the impossible fraction, since a
// partly physical leaf counts as physical), the other volumes are fractions
// of the physical part, and no witness is an impossible vehicle.
TEST(Certify, LeavesWithoutAPhysicalVehicleAreInfeasible) {
  CertifyOptions o = attitude_options();
  o.box.lower[kPJzz] = 0.0223;
  o.box.upper[kPJzz] = 0.0300;
  o.gains[kChPsi].lambda = 0.026 / o.gains[kChPsi].kd;
  o.width_limit = 1.0 / 64;
  const Certificate c = certify(o);
  ASSERT_EQ(c.message, "ok");
  EXPECT_GT(c.volume_infeasible, 0.5);
  EXPECT_LE(c.volume_infeasible, (0.0300 - 0.0238) / (0.0300 - 0.0223) + 1e-12);
  double physical = 0.0;
  bool any_infeasible = false;
  for (const CertBox& b : c.boxes) {
    const bool none = inertia_feasibility(b.box) == Feasibility::none;
    EXPECT_EQ(b.label == Label::infeasible, none);
    any_infeasible = any_infeasible || none;
    if (none) {
      EXPECT_GT(b.box.lower[kPJzz], 0.0238);
    }
    for (const Witness& w : b.witnesses) EXPECT_TRUE(inertia_feasible(w.point));
    if (!none) physical += b.box.volume_fraction(o.box);
  }
  EXPECT_TRUE(any_infeasible);
  EXPECT_NEAR(physical, 1.0 - c.volume_infeasible, 1e-12);
  EXPECT_NEAR(c.volume[2][0] + c.volume[2][1] + c.volume[2][2], 1.0, 1e-12);
  EXPECT_NE(c.verdict, Label::infeasible);
  expect_witnesses_violate(o, c);
  // A box with no vehicle at all is an invalid option, not a certificate.
  CertifyOptions none = o;
  none.box.lower[kPJzz] = 0.025;
  std::string why;
  EXPECT_FALSE(none.is_valid(&why));
  EXPECT_NE(why.find("holds no physical vehicle"), std::string::npos) << why;
}

TEST(Certify, InvalidOptionsAreAMessageNotACrash) {
  CertifyOptions o = attitude_options();
  o.box.lower[kPM] = 2.0;
  o.box.upper[kPM] = 1.0;
  const Certificate c = certify(o);
  EXPECT_TRUE(c.boxes.empty());
  EXPECT_NE(c.message.find("m: empty range"), std::string::npos) << c.message;
}

}  // namespace
}  // namespace qcd::verify
