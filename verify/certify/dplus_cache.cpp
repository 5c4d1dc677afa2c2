// The d⁺ cache of a paving (verify/certify/internal.hpp) and d⁺ on a box.
//
// Why d⁺ over a box of parameters is the largest of its values at the box's
// vertices (what DplusCache relies on; SPEC §8, verify/lumped_disturbance.hpp).
//
// d_i(z, p) = P_i(t; s_en, A_ae) + n + Q_i(x, u, Ω̄, wind; m, Jxx, Jyy, Jzz, l, Jr),
// with the noise n ∈ [0, A_sn] and the gust speed wind ∈ [0, peak] coordinates.
// (a) For fixed coordinates z, each term is affine in each parameter q
//     separately (the others fixed) or affine in 1/q with q > 0 — so monotone
//     in q on any interval:
//      - P = s_en·e_i(t) + A_ae·a_i(t): affine in s_en and in A_ae.
//      - Q for z, x, y: c(φ, θ, ψ)·u_z·(1/m − 1/m̂) + c_w·(w − v)/m: affine in
//        1/m; no J, l or Jr.
//      - Q for φ: [(Jyy − Jzz)θ̇ψ̇ + Jr·θ̇Ω̄ + l·u_φ − c_wm(w_y − ẏ)]/Jxx minus
//        its value at p̂ (a constant): affine in 1/Jxx, and, Jxx fixed, affine
//        in Jyy, in Jzz, in Jr and in l. θ alike with Jxx and Jyy swapped
//        (c_wm(w_x − ẋ)); ψ: [(Jxx − Jyy)φ̇θ̇ + u_ψ]/Jzz − const: affine in
//        1/Jzz, in Jxx and in Jyy. (These are euler_derivative's rows, which
//        mismatch_term evaluates at p and at p̂.)
// (b) If g is monotone in each coordinate q_j of a box separately (for every
//     value of the others in the box), sup_box g is attained at a vertex:
//     move q_1 to the end of its interval where g does not decrease, then q_2,
//     and so on; no move decreases g. −g is monotone in the same way.
// (c) So for each sign s and each fixed z, sup_{p∈B} s·d_i(z, p) =
//     max_{v vertex of B} s·d_i(z, v), and exchanging the suprema,
//     sup_{z, p∈B} s·d_i = max_v sup_z s·d_i(z, v).
// (d) A_sn and the gust peak only set the ranges of n and wind: a larger
//     range is a larger set, so the upper ends give the supremum (inclusion).
// (e) The terms share no coordinate and no parameter, so the sup of the sum
//     is the sum of the terms' sups, and the max over vertices of a sum of
//     functions of disjoint parameter groups is the sum of the groups'
//     maxima: U_s(B) = Σ_terms max_{v} U_{s,term}(v), d⁺_i(B) = max_s U_s(B),
//     with v ranging over the vertices of the term's own parameters only.
// Each U_{s,term}(v) is a rigorous interval branch-and-bound upper bound, so
// the assembled d⁺_i(B) is rigorous; the bounds are summed with outward
// rounding. Tests: Certify.LumpedDisturbanceIsAffineInEachParameter checks (a)
// for every channel and parameter at random points, and
// Certify.VertexBracketAgreesWithTheFullBoxBound compares the assembled
// bracket with worst_case_bound over the whole box (parameters as
// branch-and-bound coordinates).
#include "verify/certify/internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace qcd::verify {


DplusCache::DplusCache() : impl_(std::make_unique<Impl>()) {}

DplusCache::Impl& cache_impl(DplusCache& cache) { return *cache.impl_; }
DplusCache::~DplusCache() = default;
long DplusCache::entries() const { return impl_->total_entries(); }
long DplusCache::boxes() const { return impl_->total_boxes(); }
long DplusCache::checks() const { return impl_->total_checks(); }


namespace detail {


using Entry = DplusCache::Impl::Entry;

/// The vertex entries of every term of channel ch on box B, per sign.
struct ChannelTerms {
  std::array<std::array<std::vector<Entry*>, kTermCount>, 2> groups;  // [sign +, −][term]
};

/// With `ahead`: only entries that exist (else ahead->valid = false), their ids recorded.
ChannelTerms channel_terms(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& c,
                           Speculation* ahead) {
  ChannelTerms t;
  for (int k = 0; k < kTermCount; ++k) {
    // The term's vertex parameters that d_i depends on and that are free in B.
    std::vector<int> free;
    for (int j = 0; j < kParamCount; ++j)
      if (var_of(j) >= 0 && term_of(var_of(j)) == LumpedTerm(k) && !is_range_param(j) &&
          c.relevant[std::size_t(ch)][std::size_t(j)])
        free.push_back(j);
    for (std::size_t mask = 0; mask < (std::size_t(1) << free.size()); ++mask) {
      std::vector<std::pair<int, double>> values;
      for (std::size_t q = 0; q < free.size(); ++q)
        values.push_back({free[q], (mask >> q) & 1 ? box.upper[free[q]] : box.lower[free[q]]});
      // A fixed dimension gives the same vertex twice; keep it once.
      bool duplicate = false;
      for (std::size_t q = 0; q < free.size(); ++q)
        duplicate = duplicate || (((mask >> q) & 1) && box.upper[free[q]] == box.lower[free[q]]);
      if (duplicate) continue;
      for (int s = 0; s < 2; ++s) {
        Entry* e = c.entry(o, ch, LumpedTerm(k), s == 0 ? 1 : -1, box, values, !ahead);
        if (!e) {
          ahead->valid = false;
          return t;
        }
        if (ahead) ahead->entries.push_back(e->id);
        t.groups[std::size_t(s)][std::size_t(k)].push_back(e);
      }
    }
  }
  return t;
}

/// Σ_terms max_vertex upper, summed with outward rounding (argument (e)).
double sign_upper(const std::array<std::vector<Entry*>, kTermCount>& g) {
  Interval acc(0.0);
  for (const auto& term : g) {
    double m = -kInf;
    for (const Entry* e : term) m = std::max(m, e->upper());
    if (!(m > -kInf)) return kInf;
    acc += Interval(m);
  }
  return acc.upper();
}


Candidate candidate(const CertifyOptions& o, Channel ch, const ParamBox& box,
                    const std::array<std::vector<Entry*>, kTermCount>& g, int plant) {
  Candidate c;
  const BoundProblem prob = o.problem_over(box);
  c.z = midpoint_of(prob);
  c.p = beta_minimiser(ch, box);
  std::array<const Entry*, kTermCount> chosen{};
  for (int k = 0; k < kTermCount; ++k) {
    const auto& term = g[std::size_t(k)];
    const Entry* best = nullptr;
    if (k == int(LumpedTerm::plant) && plant >= 0) {
      best = term[std::size_t(plant)];
    } else {
      for (const Entry* e : term)
        if (e->bnb->has_witness() && (!best || e->lower() > best->lower())) best = e;
    }
    if (!best || !best->bnb->has_witness()) return c;
    chosen[std::size_t(k)] = best;
    for (const auto& [j, v] : best->vertex) c.p[j] = v;
  }
  for (int j = 0; j < kParamCount; ++j)
    if (enters(j) && !is_range_param(j)) c.z[var_of(j)] = c.p[j];
  for (const Entry* e : chosen)
    for (std::size_t q = 0; q < e->active.size(); ++q) c.z[e->active[q]] = e->bnb->witness()[q];
  // A_sn ≥ the noise value and peak ≥ the gust speed make z admissible for p.
  c.p[kPASn] = std::clamp(c.z[kVarNoise], box.lower[kPASn], box.upper[kPASn]);
  c.p[kPWind] = std::clamp(c.z[kVarWind], box.lower[kPWind], box.upper[kPWind]);
  c.d = std::abs(lumped_value(o.envelope.model, ch, c.z));
  c.d_lower = mignitude(lumped_enclosure_at(o.envelope.model, ch, c.z));
  c.valid = std::isfinite(c.d);
  return c;
}


/// k·β(p) in double and its rigorous upper bound.
std::pair<double, double> k_beta(const CertGains& g, Channel ch, const ParamPoint& p) {
  return {g.k * channel_beta(ch, p), (Interval(g.k) * channel_beta(ch, ParamBox{p, p})).upper()};
}

KDecision refine_k(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& cache, DplusMode mode,
                   double threshold, Speculation* ahead) {
  KDecision out;
  if (!ahead) ++cache.checks[std::size_t(ch)];
  const ChannelTerms t = channel_terms(o, ch, box, cache, ahead);
  if (ahead && !ahead->valid) return out;
  const CertGains& g = o.gains[ch];
  const long cap = o.bound.max_boxes;
  constexpr long kBatch = 32;
  for (;;) {
    const double up[2] = {sign_upper(t.groups[0]), sign_upper(t.groups[1])};
    out.upper = std::max(up[0], up[1]);
    // The best witness over both signs and, for β, over the plant vertices.
    Candidate best;
    bool violated = false;
    for (int s = 0; s < 2; ++s) {
      const auto& gs = t.groups[std::size_t(s)];
      const int plants = int(gs[std::size_t(int(LumpedTerm::plant))].size());
      for (int pl = 0; pl < plants; ++pl) {
        const Candidate c = candidate(o, ch, box, gs, pl);
        if (!c.valid) continue;
        const auto [kb, kb_upper] = k_beta(g, ch, c.p);
        const bool v = c.d_lower >= kb_upper && c.d >= kb;
        if (mode == DplusMode::decide && v && !violated) {
          violated = true;
          best = c;
        } else if (!violated && (!best.valid || c.d_lower > best.d_lower)) {
          best = c;
        }
      }
    }
    out.witness = best;
    out.lower = best.valid ? best.d_lower : 0.0;
    if (mode == DplusMode::decide) {
      if (out.upper < threshold) {
        out.label = Label::holds;
        return out;
      }
      if (violated) {
        out.label = Label::violated;
        return out;
      }
    }
    if (relative_gap(out.lower, out.upper) <= o.bound.relative_gap) return out;
    // (Under MPI a refinement runs on every rank and must end alike: there
    // the run of box checks stops between boxes instead.)
    if (!ahead && cache.responsive && ((o.interrupt && o.interrupt->load()) || Clock::now() > cache.deadline)) {
      cache.cut_short = true;
      return out;
    }
    // Refine the sign whose upper bound is larger (and, when deciding, above
    // the threshold): its term whose leading vertex has the widest bracket.
    Entry* next = nullptr;
    const int order[2] = {up[0] >= up[1] ? 0 : 1, up[0] >= up[1] ? 1 : 0};
    auto refinable = [&](const Entry* e) { return !e->bnb->exhausted() && e->bnb->boxes() < cap && e->upper() > e->lower(); };
    for (int s : order) {
      if (mode == DplusMode::decide && up[s] < threshold) continue;
      double widest = -1.0;
      for (const auto& term : t.groups[std::size_t(s)]) {
        Entry* lead = nullptr;
        for (Entry* e : term)
          if (!lead || e->upper() > lead->upper()) lead = e;
        if (lead && refinable(lead) && lead->upper() - lead->lower() > widest) {
          widest = lead->upper() - lead->lower();
          next = lead;
        }
      }
      if (!next)  // the leaders are final: any other vertex that can still move
        for (const auto& term : t.groups[std::size_t(s)])
          for (Entry* e : term)
            if (refinable(e) && e->upper() - e->lower() > widest) {
              widest = e->upper() - e->lower();
              next = e;
            }
      if (next) break;
    }
    if (!next) return out;  // every sub-search final or at its box budget
    if (ahead) {
      ahead->valid = false;
      return out;
    }
    next->bnb->run(kBatch);
    next->refined_at = ++cache.refinements[std::size_t(ch)];
  }
}


}  // namespace detail


void detail::create_entries(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& cache) {
  channel_terms(o, ch, box, cache, nullptr);
}

DplusBracket dplus_on_box(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache& cache) {
  cache_impl(cache).check_envelope(o);
  cache_impl(cache).ensure_relevance(o);
  const KDecision d = refine_k(o, ch, box, cache_impl(cache), DplusMode::tight, kInf);
  DplusBracket b;
  b.lower = d.lower;
  b.upper = d.upper;
  b.witness = d.witness.z;
  b.point = d.witness.p;
  return b;
}

}  // namespace qcd::verify
