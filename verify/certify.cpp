#include "verify/certify.hpp"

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

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "core/timing.hpp"
#include "verify/falsify.hpp"

namespace qcd::verify {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The bound coordinate of box parameter j (−1 for kf, which has none).
constexpr int var_of(int j) { return bound_var(kBoxParams[static_cast<std::size_t>(j)]); }

/// Whether parameter j enters any inequality (kf does not: SPEC §8's d_i and β_i do not depend on it).
bool enters(int j) { return var_of(j) >= 0; }

/// A_sn and the gust peak set the range [0, value] of a coordinate (argument (d)).
bool is_range_param(int j) { return j == kPASn || j == kPWind; }

bool stop_requested(const CertifyOptions& o) { return o.interrupt && o.interrupt->load(); }

/// The envelope with the box's parameters: the noise term ranges over
/// [0, A_sn] and the gust speed over [0, peak] (sup |d| is monotone in both).
BoundProblem problem_for(const CertifyOptions& o, const ParamBox& b) {
  BoundProblem p = o.envelope;
  for (int j = 0; j < kParamCount; ++j) {
    if (!enters(j)) continue;
    if (is_range_param(j))
      p.set(BoundVar(var_of(j)), 0.0, b.upper[j]);
    else
      p.set(BoundVar(var_of(j)), b.lower[j], b.upper[j]);
  }
  return p;
}

Coordinates<double> midpoint_of(const BoundProblem& p) {
  Coordinates<double> z;
  for (int i = 0; i < kVarCount; ++i) z[i] = p.lower[i] == p.upper[i] ? p.lower[i] : 0.5 * (p.lower[i] + p.upper[i]);
  return z;
}

void combine(Label* acc, Label l) {
  if (*acc == Label::violated || l == Label::violated) *acc = Label::violated;
  else if (*acc == Label::undecided || l == Label::undecided) *acc = Label::undecided;
}

/// The smallest |x| over an interval.
double mignitude(const Interval& v) { return v.lower() > 0.0 ? v.lower() : v.upper() < 0.0 ? -v.upper() : 0.0; }

double relative_gap(double lower, double upper) {
  if (upper <= lower) return 0.0;
  if (!std::isfinite(upper) || !std::isfinite(lower)) return kInf;
  return (upper - lower) / std::max(std::abs(lower), 1e-300);
}

}  // namespace

// ---------------------------------------------------------------------------
// DplusCache: one resumable branch-and-bound per (channel, term, sign, vertex)

struct DplusCache::Impl {
  /// The sup of sign·(term of d_i) with the term's parameters at one vertex.
  struct Entry {
    LumpedModel model;                      // the objective keeps a reference to it
    std::vector<int> active;                // the term's coordinates searched
    std::vector<std::pair<int, double>> vertex;  // (CertParam, value) of the term's vertex parameters
    std::unique_ptr<BoxObjective> objective;
    std::unique_ptr<BranchAndBound> bnb;
    double upper() const { return bnb->upper(); }
    double lower() const { return bnb->witness_value(); }
  };
  using Key = std::tuple<int, int, int, std::vector<double>>;
  std::map<Key, std::unique_ptr<Entry>> entries;
  long checks = 0;

  bool has_envelope = false;
  std::array<double, kVarCount> env_lower{}, env_upper{};
  QuadParams env_nominal;
  double env_wind_direction = 0.0;

  /// Relevance per channel for the current root box: the parameters whose
  /// coordinate d_i depends on (structural zeros of the interval gradient on
  /// the root box, active_coordinates).
  ParamBox relevance_root{};
  bool has_relevance = false;
  std::array<std::array<bool, kParamCount>, kChannelCount> relevant{};

  // Per certify() call.
  Clock::time_point deadline = Clock::time_point::max();
  bool cut_short = false;  // a refinement stopped by interrupt or the deadline

  long total_boxes() const {
    long n = 0;
    for (const auto& [k, e] : entries) n += e->bnb->boxes();
    return n;
  }

  void check_envelope(const CertifyOptions& o) {
    const BoundProblem& e = o.envelope;
    if (!has_envelope) {
      has_envelope = true;
      env_lower = e.lower;
      env_upper = e.upper;
      env_nominal = e.model.nominal;
      env_wind_direction = e.model.wind_direction;
      return;
    }
    const QuadParams& n = e.model.nominal;
    const bool same = env_lower == e.lower && env_upper == e.upper && env_wind_direction == e.model.wind_direction &&
                      n.m == env_nominal.m && n.Jxx == env_nominal.Jxx && n.Jyy == env_nominal.Jyy &&
                      n.Jzz == env_nominal.Jzz && n.l == env_nominal.l && n.Jr == env_nominal.Jr && n.g == env_nominal.g;
    if (!same) throw std::logic_error("DplusCache: used with a second envelope");
  }

  void ensure_relevance(const CertifyOptions& o) {
    if (has_relevance && relevance_root.lower == o.box.lower && relevance_root.upper == o.box.upper) return;
    relevance_root = o.box;
    has_relevance = true;
    const BoundProblem root = problem_for(o, o.box);
    for (int ch = 0; ch < kChannelCount; ++ch) {
      relevant[std::size_t(ch)].fill(false);
      for (int v : active_coordinates(root, Channel(ch)))
        for (int j = 0; j < kParamCount; ++j)
          if (var_of(j) == v) relevant[std::size_t(ch)][std::size_t(j)] = true;
    }
  }

  /// The entry of (ch, term, sign) with the term's vertex parameters at
  /// `values` (CertParam → value) and its range parameters' upper ends from
  /// `box`; the term's parameters that d_i does not depend on sit at the
  /// root box's values, so that the key fixes the sub-problem completely.
  Entry* entry(const CertifyOptions& o, Channel ch, LumpedTerm term, int sign, const ParamBox& box,
               const std::vector<std::pair<int, double>>& values) {
    ParamBox vb;
    vb.lower = o.box.lower;
    vb.upper = o.box.lower;
    std::vector<double> key;
    for (int j = 0; j < kParamCount; ++j) {
      if (var_of(j) < 0 || term_of(var_of(j)) != term) continue;
      const bool rel = relevant[std::size_t(ch)][std::size_t(j)];
      double v;
      if (is_range_param(j)) {
        v = rel ? box.upper[j] : o.box.upper[j];
      } else {
        v = o.box.lower[j];
        for (const auto& [q, x] : values)
          if (q == j) v = x;
      }
      vb.lower[j] = vb.upper[j] = v;
      key.push_back(v);
    }
    Key k{int(ch), int(term), sign, key};
    auto it = entries.find(k);
    if (it != entries.end()) return it->second.get();
    auto e = std::make_unique<Entry>();
    e->model = o.envelope.model;
    e->vertex = values;
    BoundProblem p = problem_for(o, vb);
    p.channels = {ch};
    for (int v : active_coordinates(p, ch))
      if (term_of(v) == term) e->active.push_back(v);
    e->objective = make_term_objective(e->model, ch, term, sign, midpoint_of(p), e->active);
    std::vector<Interval> root;
    for (int v : e->active) root.emplace_back(p.lower[v], p.upper[v]);
    e->bnb = std::make_unique<BranchAndBound>(*e->objective, std::move(root));
    Entry* out = e.get();
    entries.emplace(std::move(k), std::move(e));
    return out;
  }
};

DplusCache::DplusCache() : impl_(std::make_unique<Impl>()) {}

DplusCache::Impl& cache_impl(DplusCache& cache) { return *cache.impl_; }
DplusCache::~DplusCache() = default;
long DplusCache::entries() const { return long(impl_->entries.size()); }
long DplusCache::boxes() const { return impl_->total_boxes(); }
long DplusCache::checks() const { return impl_->checks; }

namespace {

using Entry = DplusCache::Impl::Entry;

/// The vertex entries of every term of channel ch on box B, per sign.
struct ChannelTerms {
  std::array<std::array<std::vector<Entry*>, kTermCount>, 2> groups;  // [sign +, −][term]
};

ChannelTerms channel_terms(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& c) {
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
      for (int s = 0; s < 2; ++s) t.groups[std::size_t(s)][std::size_t(k)].push_back(
          c.entry(o, ch, LumpedTerm(k), s == 0 ? 1 : -1, box, values));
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

/// A witness point: the terms' branch-and-bound witnesses combined at one
/// vertex (per term the entry with the best witness; the plant term's entry
/// `plant` when ≥ 0, as its vertex fixes β), with its parameter point in B.
struct Candidate {
  bool valid = false;
  Coordinates<double> z{};
  ParamPoint p{};
  double d = 0.0;       ///< |d_i(z)| in double
  double d_lower = 0.0; ///< rigorous lower bound of |d_i(z)|
};

Candidate candidate(const CertifyOptions& o, Channel ch, const ParamBox& box,
                    const std::array<std::vector<Entry*>, kTermCount>& g, int plant) {
  Candidate c;
  const BoundProblem prob = problem_for(o, box);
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

/// The outcome of refining d⁺_i(B) against the k inequality.
struct KDecision {
  Label label = Label::undecided;
  double lower = 0.0, upper = kInf;  ///< rigorous bracket of d⁺_i(B)
  Candidate witness;                 ///< attains `lower`
};

/// k·β(p) in double and its rigorous upper bound.
std::pair<double, double> k_beta(const CertGains& g, Channel ch, const ParamPoint& p) {
  return {g.k * channel_beta(ch, p), (Interval(g.k) * channel_beta(ch, ParamBox{p, p})).upper()};
}

KDecision refine_k(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& cache, DplusMode mode,
                   double threshold) {
  ++cache.checks;
  const ChannelTerms t = channel_terms(o, ch, box, cache);
  const CertGains& g = o.gains[ch];
  const long cap = o.bound.max_boxes;
  constexpr long kBatch = 32;
  KDecision out;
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
    if ((o.interrupt && o.interrupt->load()) || Clock::now() > cache.deadline) {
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
    next->bnb->run(kBatch);
  }
}

}  // namespace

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

int param_index(std::string_view name) {
  const std::optional<Param> p = find_param(name);
  return p ? box_index(*p) : -1;
}

std::string_view label_name(Label l) {
  switch (l) {
    case Label::holds: return "holds";
    case Label::violated: return "violated";
    case Label::infeasible: return "infeasible";
    default: return "undecided";
  }
}

namespace {
// The three triangle inequalities a + b ≥ c of principal inertias (the
// registry's kInertiaTriangle), as (a, b, c) box indices.
constexpr std::array<std::array<int, 3>, 3> kTriangle = [] {
  std::array<std::array<int, 3>, 3> t{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t[r][c] = box_index(kInertiaTriangle[r][c]);
  return t;
}();
double triangle_slack(const ParamPoint& hi) { return inertia_triangle_slack(hi[kPJxx], hi[kPJyy], hi[kPJzz]); }
}  // namespace

Feasibility inertia_feasibility(const ParamBox& box) {
  const double slack = triangle_slack(box.upper);
  bool whole = true;
  for (const auto& t : kTriangle) {
    const double best = box.upper[t[0]] + box.upper[t[1]] - box.lower[t[2]];   // the most any point has
    const double worst = box.lower[t[0]] + box.lower[t[1]] - box.upper[t[2]];  // the least
    if (best + slack < 0.0) return Feasibility::none;
    if (worst + slack < 0.0) whole = false;
  }
  return whole ? Feasibility::whole : Feasibility::partial;
}

bool inertia_feasible(const ParamPoint& p) {
  const double slack = triangle_slack(p);
  for (const auto& t : kTriangle)
    if (p[t[0]] + p[t[1]] + slack < p[t[2]]) return false;
  return true;
}

double ParamBox::volume_fraction(const ParamBox& root) const {
  double v = 1.0;
  for (int j = 0; j < kParamCount; ++j)
    if (root.upper[j] > root.lower[j]) v *= (upper[j] - lower[j]) / (root.upper[j] - root.lower[j]);
  return v;
}

bool ParamBox::contains(const ParamPoint& p) const {
  for (int j = 0; j < kParamCount; ++j)
    if (!(p[j] >= lower[j] && p[j] <= upper[j])) return false;
  return true;
}

ParamPoint ParamBox::midpoint() const {
  ParamPoint p;
  for (int j = 0; j < kParamCount; ++j) p[j] = lower[j] == upper[j] ? lower[j] : 0.5 * (lower[j] + upper[j]);
  return p;
}

double channel_beta(Channel ch, const ParamPoint& p) {
  switch (ch) {
    case kChPhi: return p[kPL] / p[kPJxx];
    case kChTheta: return p[kPL] / p[kPJyy];
    case kChPsi: return 1.0 / p[kPJzz];
    default: return 1.0;
  }
}

Interval channel_beta(Channel ch, const ParamBox& b) {
  auto iv = [&](int j) { return Interval(b.lower[j], b.upper[j]); };
  switch (ch) {
    case kChPhi: return iv(kPL) / iv(kPJxx);
    case kChTheta: return iv(kPL) / iv(kPJyy);
    case kChPsi: return Interval(1.0) / iv(kPJzz);
    default: return Interval(1.0);
  }
}

ParamPoint beta_minimiser(Channel ch, const ParamBox& b) {
  ParamPoint p = b.midpoint();
  p[kPL] = b.lower[kPL];
  if (ch == kChPhi) p[kPJxx] = b.upper[kPJxx];
  if (ch == kChTheta) p[kPJyy] = b.upper[kPJyy];
  if (ch == kChPsi) p[kPJzz] = b.upper[kPJzz];
  return p;
}

ParamPoint CertifyOptions::nominal() const {
  const QuadParams& n = envelope.model.nominal;
  // Vehicle parameters from the controller's vehicle, disturbance scales
  // (and the ranges' upper ends) from the envelope.
  ParamPoint p;
  for (int j = 0; j < kParamCount; ++j) {
    const Param q = kBoxParams[static_cast<std::size_t>(j)];
    p[j] = param_info(q).home == ParamHome::vehicle ? vehicle_value(n, q) : envelope.upper[var_of(j)];
  }
  return p;
}

bool CertifyOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  if (inertia_feasibility(box) == Feasibility::none)
    why << "box: holds no physical vehicle (an inertia triangle inequality Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx or "
           "Jzz + Jxx >= Jyy fails on all of it); ";
  for (int j = 0; j < kParamCount; ++j) {
    const std::string name(kParamNames[j]);
    if (!std::isfinite(box.lower[j]) || !std::isfinite(box.upper[j]))
      why << name << ": bounds must be finite; ";
    else if (box.lower[j] > box.upper[j])
      why << name << ": empty range, lower " << box.lower[j] << " > upper " << box.upper[j] << "; ";
  }
  auto sign = [](int j) { return param_info(kBoxParams[static_cast<std::size_t>(j)]).sign; };
  for (int j = 0; j < kParamCount; ++j)
    if (sign(j) == ParamSign::positive && !(box.lower[j] > 0.0))
      why << kParamNames[j] << ": must be > 0 on the whole box, found lower " << box.lower[j] << "; ";
  for (int j = 0; j < kParamCount; ++j)
    if (sign(j) == ParamSign::nonnegative && box.lower[j] < 0.0)
      why << kParamNames[j] << ": must be >= 0, found lower " << box.lower[j] << "; ";
  if (channels.empty()) why << "channels: none selected; ";
  for (Channel ch : channels) {
    const CertGains& g = gains[ch];
    if (!std::isfinite(g.lambda) || !std::isfinite(g.k) || !(g.kd > 0.0))
      why << "gains of " << kChannelNames[ch] << ": need finite lambda, k and kd > 0; ";
  }
  if (!seed_form && !energy_form) why << "inequalities: none selected; ";
  if (!(width_limit > 0.0) || !(width_limit <= 1.0)) why << "width_limit must be in (0, 1]; ";
  if (max_boxes < 1) why << "max_boxes must be >= 1; ";
  if (!(time_limit > 0.0)) why << "time_limit must be > 0; ";
  std::string e;
  BoundProblem p = envelope;
  if (!p.is_valid(&e)) why << "envelope: " << e << "; ";
  if (!bound.is_valid(&e)) why << "bound options: " << e << "; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}


/// A box's label over the selected forms together.
static Label selected_label(const CertifyOptions& o, const std::array<Label, kFormCount>& form_label) {
  Label l = Label::holds;
  if (o.seed_form) combine(&l, form_label[kFormSeed]);
  if (o.energy_form) combine(&l, form_label[kFormEnergy]);
  return l;
}

CertBox check_box(const CertifyOptions& o, const ParamBox& box, const std::vector<std::array<bool, 2>>& proved,
                  DplusCache& cache, DplusMode mode) {
  cache_impl(cache).check_envelope(o);
  cache_impl(cache).ensure_relevance(o);
  CertBox out;
  out.box = box;
  const std::size_t n = o.channels.size();
  out.channels.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Channel ch = o.channels[j];
    const CertGains& g = o.gains[ch];
    ChannelCheck& c = out.channels[j];
    c.channel = ch;
    c.dplus_lower = c.dplus_upper = std::nan("");
    // SPEC §8, seed λ form: λ > 1/(β kd) on the whole box.
    const Interval rhs = Interval(1.0) / (channel_beta(ch, box) * Interval(g.kd));
    c.lambda.lhs = g.lambda;
    c.lambda.rhs = rhs.upper();
    if (proved[j][0]) {
      c.lambda.label = Label::holds;
      c.lambda.skipped = true;
    } else if (g.lambda > rhs.upper()) {
      c.lambda.label = Label::holds;
    } else {
      const ParamPoint pw = beta_minimiser(ch, box);
      const double r = 1.0 / (channel_beta(ch, pw) * g.kd);
      if (g.lambda <= r) {
        c.lambda.label = Label::violated;
        c.lambda_fails_everywhere = g.lambda <= rhs.lower();
        if (o.seed_form) out.witnesses.push_back({pw, ch, "lambda", kFormSeed, g.lambda, r, {}});
      }
    }
    // k > d⁺/β: k·min β > d⁺(B).
    c.k.lhs = (Interval(g.k) * channel_beta(ch, box)).lower();
    if (proved[j][1] && mode == DplusMode::decide) {
      c.k.label = Label::holds;
      c.k.skipped = true;
      continue;
    }
    const KDecision d = refine_k(o, ch, box, cache_impl(cache), mode, c.k.lhs);
    c.dplus_lower = d.lower;
    c.dplus_upper = d.upper;
    c.k.rhs = d.upper;
    c.has_dplus_witness = d.witness.valid;
    if (d.witness.valid) c.dplus_witness = d.witness.z;
    if (d.upper < c.k.lhs) {
      c.k.label = Label::holds;
      continue;
    }
    if (!d.witness.valid) continue;
    // The witness z attains |d_i(z)| ≥ lower; it violates at its own p when |d_i(z)| ≥ k β(p).
    const ParamPoint& pw = d.witness.p;
    const auto [lhs, lhs_upper] = k_beta(g, ch, pw);
    if (!(d.witness.d_lower >= lhs_upper && d.witness.d >= lhs)) continue;
    c.k.label = Label::violated;
    // Fails on all of B when k·max β ≤ min over p ∈ B of |d_i| at the witness's (t, x, u).
    Coordinates<Interval> zi;
    for (int v = 0; v < kVarCount; ++v) zi[v] = Interval(d.witness.z[v]);
    for (int q = 0; q < kParamCount; ++q)
      if (enters(q) && !is_range_param(q)) zi[var_of(q)] = Interval(box.lower[q], box.upper[q]);
    zi[kVarNoise] = Interval(std::min(d.witness.z[kVarNoise], box.lower[kPASn]));
    zi[kVarWind] = Interval(std::min(d.witness.z[kVarWind], box.lower[kPWind]));
    const Interval dz = lumped_disturbance<Interval>(o.envelope.model, ch, zi);
    c.k_fails_everywhere = (Interval(g.k) * channel_beta(ch, box)).upper() <= mignitude(dz);
    for (int f = 0; f < kFormCount; ++f)
      if (f == kFormSeed ? o.seed_form : o.energy_form)
        out.witnesses.push_back({pw, ch, "k", f, lhs, d.witness.d, d.witness.z});
  }
  // Energy form: any λ > 0.
  for (std::size_t j = 0; j < n; ++j) {
    const Channel ch = o.channels[j];
    const CertGains& g = o.gains[ch];
    ChannelCheck& c = out.channels[j];
    const double dp = c.dplus_upper;
    c.ultimate_bound = g.lambda > 0.0 ? (Interval(g.k) / Interval(g.lambda) +
                                         Interval(std::isnan(dp) ? 0.0 : dp) /
                                             (channel_beta(ch, box) * Interval(g.lambda)))
                                            .upper()
                                      : kInf;
    if (std::isnan(dp)) c.ultimate_bound = std::nan("");
    if (!(g.lambda > 0.0) && o.energy_form)
      out.witnesses.push_back({box.midpoint(), ch, "lambda_positive", kFormEnergy, g.lambda, 0.0, {}});
  }
  Label seed = Label::holds, energy = Label::holds;
  for (const ChannelCheck& c : out.channels) {
    combine(&seed, c.lambda.label);
    combine(&seed, c.k.label);
    combine(&energy, c.k.label);
    if (!(o.gains[c.channel].lambda > 0.0)) energy = Label::violated;
  }
  out.form_label = {seed, energy};
  for (const ChannelCheck& c : out.channels) {
    if (c.lambda_fails_everywhere || c.k_fails_everywhere) out.form_wholly_violated[kFormSeed] = true;
    if (c.k_fails_everywhere || !(o.gains[c.channel].lambda > 0.0)) out.form_wholly_violated[kFormEnergy] = true;
  }
  out.wholly_violated = (o.seed_form && out.form_wholly_violated[kFormSeed]) ||
                        (o.energy_form && out.form_wholly_violated[kFormEnergy]);
  out.label = selected_label(o, out.form_label);
  return out;
}

/// On a box that is only partly physical: a witness at a vehicle that cannot
/// exist proves nothing (SPEC §8), so it is dropped, and a form violated only
/// by such witnesses, and not on the whole box, is undecided (the paving
/// splits it further).
static void drop_infeasible_witnesses(const CertifyOptions& o, CertBox* b) {
  std::vector<Witness> kept;
  for (const Witness& w : b->witnesses)
    if (inertia_feasible(w.point)) kept.push_back(w);
  if (kept.size() == b->witnesses.size()) return;
  b->witnesses = std::move(kept);
  for (int f = 0; f < kFormCount; ++f) {
    if (b->form_label[std::size_t(f)] != Label::violated || b->form_wholly_violated[std::size_t(f)]) continue;
    bool witnessed = false;
    for (const Witness& w : b->witnesses) witnessed = witnessed || w.form == f;
    if (!witnessed) b->form_label[std::size_t(f)] = Label::undecided;
  }
  b->label = selected_label(o, b->form_label);
}

bool CertBox::unresolved(bool seed_form, bool energy_form) const {
  for (int f = 0; f < kFormCount; ++f) {
    if (!(f == kFormSeed ? seed_form : energy_form)) continue;
    if (form_label[std::size_t(f)] == Label::undecided) return true;
    if (form_label[std::size_t(f)] == Label::violated && !form_wholly_violated[std::size_t(f)]) return true;
  }
  return false;
}


Certificate certify(const CertifyOptions& o, DplusCache* shared) {
  const auto t0 = Clock::now();
  Certificate cert;
  std::string why;
  if (!o.is_valid(&why)) {
    cert.message = "invalid options: " + why;
    return cert;
  }
  DplusCache local;
  DplusCache& cache = shared ? *shared : local;
  cache_impl(cache).check_envelope(o);
  const long entries0 = cache.entries(), boxes0 = cache.boxes(), checks0 = cache.checks();
  cache_impl(cache).deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.time_limit));
  cache_impl(cache).cut_short = false;
  struct Pending {
    ParamBox box;
    std::vector<std::array<bool, 2>> proved;
    int depth;
  };
  std::deque<Pending> queue;
  queue.push_back({o.box, std::vector<std::array<bool, 2>>(o.channels.size(), {false, false}), 0});
  auto last_report = Clock::now();
  auto decided = [&](Label l) {
    double v = 0.0;
    for (const CertBox& b : cert.boxes)
      if (b.label == l) v += b.box.volume_fraction(o.box);
    return v;
  };
  bool stopped = false;
  while (!queue.empty()) {
    if (stop_requested(o) || cert.boxes_examined >= o.max_boxes) {
      stopped = true;
      break;
    }
    if (seconds_since(t0) > o.time_limit) {
      stopped = cert.timed_out = true;
      break;
    }
    Pending item = std::move(queue.front());
    queue.pop_front();
    const Feasibility feasibility = inertia_feasibility(item.box);
    if (feasibility == Feasibility::none) {  // no vehicle here: no check, no split
      CertBox b;
      b.box = item.box;
      b.depth = item.depth;
      b.label = Label::infeasible;
      b.form_label = {Label::infeasible, Label::infeasible};
      cert.boxes.push_back(std::move(b));
      ++cert.boxes_examined;
      continue;
    }
    CertBox b = check_box(o, item.box, item.proved, cache);
    b.depth = item.depth;
    ++cert.boxes_examined;
    if (feasibility == Feasibility::partial) drop_infeasible_witnesses(o, &b);
    // Split when a selected form is unresolved and the box is wider than the limit.
    int split = -1;
    double widest = 0.0;
    for (int j = 0; j < kParamCount; ++j) {
      if (!enters(j) || !(o.box.upper[j] > o.box.lower[j])) continue;
      const double w = (item.box.upper[j] - item.box.lower[j]) / (o.box.upper[j] - o.box.lower[j]);
      if (w > widest) {
        widest = w;
        split = j;
      }
    }
    // A partly physical leaf is not split for that alone (the paper vehicle
    // lies 6 % from Jxx + Jyy = Jzz: a box of inertias would be paved along
    // that surface): it counts as physical, its proof covers its physical
    // part and its witnesses are physical (drop_infeasible_witnesses).
    const bool undecided = b.unresolved(o.seed_form, o.energy_form);
    // The slack keeps a box of exactly the limit's width (up to rounding of
    // the quotient) from being split once more.
    if (undecided && split >= 0 && widest > o.width_limit * (1.0 + 1e-9)) {
      std::vector<std::array<bool, 2>> proved = item.proved;
      for (std::size_t j = 0; j < b.channels.size(); ++j) {
        proved[j][0] = b.channels[j].lambda.label == Label::holds;
        proved[j][1] = b.channels[j].k.label == Label::holds;
      }
      const double mid = 0.5 * (item.box.lower[split] + item.box.upper[split]);
      Pending lo{item.box, proved, item.depth + 1}, hi{item.box, proved, item.depth + 1};
      lo.box.upper[split] = mid;
      hi.box.lower[split] = mid;
      queue.push_back(std::move(lo));
      queue.push_back(std::move(hi));
    } else {
      cert.boxes.push_back(std::move(b));
    }
    if (o.progress && seconds_since(last_report) > 1.0) {
      last_report = Clock::now();
      o.progress({cert.boxes_examined, decided(Label::holds), decided(Label::violated), decided(Label::undecided),
                  seconds_since(t0)});
    }
  }
  // Boxes left when stopping: undecided leaves, unexamined.
  for (Pending& item : queue) {
    CertBox b;
    b.box = item.box;
    b.depth = item.depth;
    cert.boxes.push_back(std::move(b));
  }
  if (cache_impl(cache).cut_short && !stop_requested(o)) cert.timed_out = true;
  cert.partial = (stopped && !queue.empty()) || cache_impl(cache).cut_short;
  for (const CertBox& b : cert.boxes)
    if (b.label == Label::infeasible) cert.volume_infeasible += b.box.volume_fraction(o.box);
  // Fractions of the physical part of P (all of it when no leaf is infeasible).
  const double physical = 1.0 - cert.volume_infeasible;
  for (const CertBox& b : cert.boxes) {
    if (b.label == Label::infeasible) continue;
    const double v = cert.volume_infeasible > 0.0 ? b.box.volume_fraction(o.box) / physical : b.box.volume_fraction(o.box);
    cert.volume[0][int(b.form_label[0])] += v;
    cert.volume[1][int(b.form_label[1])] += v;
    cert.volume[2][int(b.label)] += v;
    if (b.unresolved(o.seed_form, o.energy_form)) cert.volume_unresolved += v;
  }
  auto verdict_of = [&](int f) {
    Label l = Label::holds;
    for (const CertBox& b : cert.boxes)
      if (b.label != Label::infeasible) combine(&l, f < 2 ? b.form_label[std::size_t(f)] : b.label);
    return l;
  };
  cert.form_verdict = {verdict_of(0), verdict_of(1)};
  cert.verdict = verdict_of(2);
  cert.bound_calls = cache.checks() - checks0;
  cert.bound_entries = cache.entries() - entries0;
  cert.bound_boxes = cache.boxes() - boxes0;
  cert.seconds = seconds_since(t0);
  cert.message = stop_requested(o)   ? "interrupted: boxes left are undecided"
                 : cert.timed_out    ? "stopped by the time_limit safety net: boxes left are undecided"
                 : cert.partial      ? "stopped at the box budget (max_boxes) with boxes left"
                                     : "ok";
  if (o.progress)
    o.progress({cert.boxes_examined, cert.volume[2][0], cert.volume[2][1], cert.volume[2][2], cert.seconds});
  return cert;
}

std::string Certificate::BriefReport() const {
  char line[320];
  std::snprintf(line, sizeof line,
                "verdict %s (seed form %s, energy form %s); %zu leaves, %ld boxes examined, %ld d+ brackets "
                "(%ld sub-searches, %ld branch-and-bound boxes), %.2f s; volume holds %.4f violated %.4f "
                "undecided %.4f%s\n",
                std::string(label_name(verdict)).c_str(), std::string(label_name(form_verdict[0])).c_str(),
                std::string(label_name(form_verdict[1])).c_str(), boxes.size(), boxes_examined, bound_calls,
                bound_entries, bound_boxes, seconds, volume[2][0], volume[2][1], volume[2][2],
                partial ? " (partial)" : "");
  return line;
}

ParamBox scaled_box(const ParamPoint& nominal, const std::vector<int>& which, double delta) {
  ParamBox b;
  b.lower = b.upper = nominal;
  for (int j : which) {
    const double a = nominal[j] * (1.0 - delta), c = nominal[j] * (1.0 + delta);
    b.lower[j] = std::min(a, c);
    b.upper[j] = std::max(a, c);
  }
  return b;
}


MarginResult certify_margin(const CertifyOptions& options, const std::vector<int>& which, double delta_max,
                            double tolerance, DplusCache* shared) {
  MarginResult r;
  const ParamPoint nominal = options.nominal();
  DplusCache local;
  DplusCache& cache = shared ? *shared : local;
  auto certified = [&](double delta, ParamBox* box) {
    CertifyOptions o = options;
    o.box = scaled_box(nominal, which, delta);
    o.progress = nullptr;
    *box = o.box;
    ++r.steps;
    return certify(o, &cache).verdict == Label::holds;
  };
  ParamBox box;
  if (!certified(0.0, &box)) {
    r.delta = 0.0;
    r.delta_upper = 0.0;
    r.box = box;
    return r;
  }
  r.box = box;
  if (certified(delta_max, &box)) {
    r.delta = r.delta_upper = delta_max;
    r.saturated = true;
    r.box = box;
    return r;
  }
  double lo = 0.0, hi = delta_max;
  while (hi - lo > tolerance && !(options.interrupt && options.interrupt->load())) {
    const double mid = 0.5 * (lo + hi);
    if (certified(mid, &box)) {
      lo = mid;
      r.box = box;
    } else {
      hi = mid;
    }
  }
  r.delta = lo;
  r.delta_upper = hi;
  return r;
}

std::vector<ParamPoint> falsification_points(const ParamBox& box, int count, unsigned long seed) {
  std::vector<int> free;
  for (int j = 0; j < kParamCount; ++j)
    if (box.upper[j] > box.lower[j]) free.push_back(j);
  std::vector<ParamPoint> pts;
  const std::size_t nc = free.size() <= 10 ? (std::size_t(1) << free.size()) : 0;
  for (std::size_t mask = 0; mask < nc; ++mask) {
    ParamPoint p = box.lower;
    for (std::size_t k = 0; k < free.size(); ++k)
      p[free[k]] = (mask >> k) & 1 ? box.upper[free[k]] : box.lower[free[k]];
    pts.push_back(p);
  }
  // Then Sobol points with a seeded shift (verify/falsify.hpp's sobol_points).
  const std::vector<double> lo(box.lower.begin(), box.lower.end()), hi(box.upper.begin(), box.upper.end());
  for (const std::vector<double>& x : sobol_points(lo, hi, count, seed)) {
    ParamPoint p;
    std::copy(x.begin(), x.end(), p.begin());
    pts.push_back(p);
  }
  return pts;
}

}  // namespace qcd::verify
