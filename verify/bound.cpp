#include "verify/bound.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>

#include "verify/branch_and_bound.hpp"
#include "verify/dual.hpp"
#include "verify/worst_case_nlp.hpp"
#include "core/timing.hpp"

namespace qcd::verify {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxActive = 16;  // the most coordinates any channel's d_i has (φ, θ: 16)
using Clock = std::chrono::steady_clock;


Coordinates<double> midpoint(const BoundProblem& p) {
  Coordinates<double> z;
  for (int i = 0; i < kVarCount; ++i) z[i] = p.lower[i] == p.upper[i] ? p.lower[i] : 0.5 * (p.lower[i] + p.upper[i]);
  return z;
}

/// One term of sign·d_i as a function of its active coordinates, for the
/// branch-and-bound. N ≥ active.size() partials are carried.
template <int N>
class TermObjective final : public BoxObjective {
 public:
  TermObjective(const LumpedModel& model, Channel ch, LumpedTerm term, int sign, const Coordinates<double>& base,
                std::vector<int> active, bool physical)
      : model_(model), ch_(ch), term_(term), sign_(sign), base_(base), active_(std::move(active)), physical_(physical) {}

  int dimension() const override { return int(active_.size()); }

  void enclose(const std::vector<Interval>& box, Interval* value, std::vector<Interval>* gradient) const override {
    using D = Dual<Interval, N>;
    Coordinates<D> z;
    for (int i = 0; i < kVarCount; ++i) z[i] = D(Interval(base_[i]));
    for (std::size_t k = 0; k < active_.size(); ++k) z[active_[k]] = D::variable(box[k], int(k));
    const D r = lumped_term<D>(model_, ch_, term_, z);
    *value = sign_ > 0 ? r.a : -r.a;
    gradient->resize(active_.size());
    for (std::size_t k = 0; k < active_.size(); ++k) (*gradient)[k] = sign_ > 0 ? r.v[k] : -r.v[k];
  }

  Interval enclose_point(const std::vector<double>& x) const override {
    Coordinates<Interval> z;
    for (int i = 0; i < kVarCount; ++i) z[i] = Interval(base_[i]);
    for (std::size_t k = 0; k < active_.size(); ++k) z[active_[k]] = Interval(x[k]);
    const Interval r = lumped_term<Interval>(model_, ch_, term_, z);
    return sign_ > 0 ? r : -r;
  }

  /// The physical vehicles of the box: the inertia triangle inequalities
  /// (SPEC §8), when the search ranges over an inertia. With the inertias
  /// fixed (a paving's vertex, verify/certify/dplus_cache.cpp) every point
  /// counts: a vertex sup bounds the box around it, physical or not.
  Feasibility feasibility(const std::vector<Interval>& box) const override {
    std::array<double, 3> lo{base_[kVarJxx], base_[kVarJyy], base_[kVarJzz]}, hi = lo;
    bool ranges = false;
    for (std::size_t k = 0; k < active_.size(); ++k)
      for (int i = 0; i < 3; ++i)
        if (active_[k] == kVarJxx + i) {
          lo[std::size_t(i)] = box[k].lower();
          hi[std::size_t(i)] = box[k].upper();
          ranges = true;
        }
    return ranges && physical_ ? inertia_box_feasibility(lo, hi) : Feasibility::whole;
  }

 private:
  const LumpedModel& model_;
  Channel ch_;
  LumpedTerm term_;
  int sign_;
  Coordinates<double> base_;
  std::vector<int> active_;
  bool physical_ = false;
};

/// Seeded Latin-hypercube points in the box of the active coordinates.
std::vector<std::vector<double>> latin_hypercube(int count, const std::vector<double>& lo, const std::vector<double>& hi,
                                                 std::mt19937_64& rng) {
  const std::size_t n = lo.size();
  std::vector<std::vector<double>> pts(static_cast<std::size_t>(count), std::vector<double>(n));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> perm(static_cast<std::size_t>(count));
  for (std::size_t k = 0; k < n; ++k) {
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int s = 0; s < count; ++s) {
      const double u = (perm[std::size_t(s)] + unit(rng)) / count;
      pts[std::size_t(s)][k] = lo[k] + u * (hi[k] - lo[k]);
    }
  }
  return pts;
}

const char* termination_name(bool converged, bool decided, bool interrupted, bool timed_out, bool unbounded) {
  if (decided) return "decided";
  if (converged) return "gap";
  if (interrupted) return "interrupted";
  if (timed_out) return "time_limit";
  if (unbounded) return "unbounded";
  return "max_boxes";
}

double relative_gap(double lower, double upper) {
  if (upper <= lower) return 0.0;
  if (!std::isfinite(upper) || !std::isfinite(lower)) return kInf;
  return (upper - lower) / std::max(std::abs(lower), 1e-300);
}

}  // namespace

std::unique_ptr<BoxObjective> make_term_objective(const LumpedModel& model, Channel ch, LumpedTerm term, int sign,
                                                  const Coordinates<double>& base, std::vector<int> active,
                                                  bool physical) {
  if (active.size() > std::size_t(kMaxActive)) throw std::logic_error("make_term_objective: too many active coordinates");
  if (active.size() <= 4) return std::make_unique<TermObjective<4>>(model, ch, term, sign, base, std::move(active), physical);
  if (active.size() <= 8) return std::make_unique<TermObjective<8>>(model, ch, term, sign, base, std::move(active), physical);
  return std::make_unique<TermObjective<16>>(model, ch, term, sign, base, std::move(active), physical);
}

// ---------------------------------------------------------------------------
// Problem and options

StateEnvelope state_envelope(const BoundProblem& p) {
  StateEnvelope e;
  for (int i = 0; i < kStateSize; ++i) {
    e.lower[std::size_t(i)] = p.lower[std::size_t(state_var(i))];
    e.upper[std::size_t(i)] = p.upper[std::size_t(state_var(i))];
  }
  for (int i = 0; i < kInputSize; ++i) {
    e.input_lower[std::size_t(i)] = p.lower[std::size_t(kVarInput0 + i)];
    e.input_upper[std::size_t(i)] = p.upper[std::size_t(kVarInput0 + i)];
  }
  return e;
}

BoundProblem BoundProblem::with_nominal(const QuadParams& nominal, double horizon) {
  BoundProblem p;
  p.model.nominal = nominal;
  p.lower.fill(0.0);
  p.upper.fill(0.0);
  p.set(kVarT, 0.0, horizon);
  p.set(kVarSEn, 1.0, 1.0);
  p.set(kVarAAe, 1.0, 1.0);
  for (Param q : kBoundVehicleParams) {
    const double v = vehicle_value(nominal, q);
    p.set(BoundVar(bound_var(q)), v, v);
  }
  return p;
}

bool BoundProblem::is_valid(std::string* error) const {
  std::ostringstream why;
  for (int i = 0; i < kVarCount; ++i) {
    const std::string name(kVarNames[i]);
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]))
      why << name << ": bounds must be finite, found [" << lower[i] << ", " << upper[i] << "]; ";
    else if (lower[i] > upper[i])
      why << name << ": empty box, lower " << lower[i] << " > upper " << upper[i] << "; ";
  }
  if (!(upper[kVarT] > 0.0)) why << "t: the horizon must be > 0, found " << upper[kVarT] << "; ";
  if (lower[kVarT] < 0.0) why << "t: must start at or after 0, found " << lower[kVarT] << "; ";
  for (Param q : kBoundVehicleParams)
    if (const int i = bound_var(q); param_info(q).sign == ParamSign::positive && !(lower[i] > 0.0))
      why << kVarNames[i] << ": must be > 0 on the whole box, found lower " << lower[i] << "; ";
  for (Param q : kBoundVehicleParams)
    if (const int i = bound_var(q); param_info(q).sign == ParamSign::nonnegative && lower[i] < 0.0)
      why << kVarNames[i] << ": must be >= 0, found lower " << lower[i] << "; ";
  for (int i : {kVarNoise, kVarWind})
    if (lower[i] < 0.0) why << kVarNames[i] << ": must be >= 0, found lower " << lower[i] << "; ";
  for (int i : {state_var(kPhi), state_var(kTheta)})
    if (std::max(std::abs(lower[i]), std::abs(upper[i])) >= M_PI / 2)
      why << kVarNames[i] << ": |angle| must stay below pi/2, found [" << lower[i] << ", " << upper[i] << "]; ";
  if (inertia_box_feasibility({lower[kVarJxx], lower[kVarJyy], lower[kVarJzz]},
                              {upper[kVarJxx], upper[kVarJyy], upper[kVarJzz]}) == Feasibility::none)
    why << "parameters: the box holds no physical vehicle (an inertia triangle inequality Jxx + Jyy >= Jzz, "
           "Jyy + Jzz >= Jxx or Jzz + Jxx >= Jyy fails on all of it); ";
  if (channels.empty()) why << "channels: none selected; ";
  std::string e;
  if (!qcd::is_valid(model.nominal, &e)) why << "nominal vehicle: " << e << "; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

bool BoundOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  if (!(relative_gap > 0.0) || !std::isfinite(relative_gap)) why << "relative_gap must be > 0; ";
  if (max_boxes < 1) why << "max_boxes must be >= 1; ";
  if (!(time_limit > 0.0)) why << "time_limit must be > 0; ";
  if (ipopt_starts < 0) why << "ipopt_starts must be >= 0; ";
  if (!(ipopt_tol > 0.0)) why << "ipopt_tol must be > 0; ";
  if (ipopt_max_iter < 1) why << "ipopt_max_iter must be >= 1; ";
  if (ipopt_print_level < 0 || ipopt_print_level > 12) why << "ipopt_print_level must be in [0, 12]; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

// ---------------------------------------------------------------------------
// Evaluation

double lumped_value(const LumpedModel& model, Channel ch, const Coordinates<double>& z) {
  return lumped_disturbance<double>(model, ch, z);
}

Interval lumped_enclosure_at(const LumpedModel& model, Channel ch, const Coordinates<double>& z) {
  Coordinates<Interval> zi;
  for (int i = 0; i < kVarCount; ++i) zi[i] = Interval(z[i]);
  return lumped_disturbance<Interval>(model, ch, zi);
}

void lumped_derivatives(const LumpedModel& model, Channel ch, int sign, const std::vector<int>& active,
                        const Coordinates<double>& z, double* value, std::vector<double>* gradient,
                        std::vector<double>* hessian) {
  const std::size_t n = active.size();
  if (n > std::size_t(kMaxActive)) throw std::logic_error("lumped_derivatives: too many active coordinates");
  if (hessian == nullptr) {
    using D = Dual<double, kMaxActive>;
    Coordinates<D> zd;
    for (int i = 0; i < kVarCount; ++i) zd[i] = D(z[i]);
    for (std::size_t k = 0; k < n; ++k) zd[active[k]] = D::variable(z[active[k]], int(k));
    const D r = lumped_disturbance<D>(model, ch, zd);
    *value = sign * r.a;
    gradient->resize(n);
    for (std::size_t k = 0; k < n; ++k) (*gradient)[k] = sign * r.v[k];
    return;
  }
  // Forward over forward: the outer partials of the inner gradient are the Hessian.
  using D1 = Dual<double, kMaxActive>;
  using D2 = Dual<D1, kMaxActive>;
  Coordinates<D2> zd;
  for (int i = 0; i < kVarCount; ++i) zd[i] = D2(z[i]);
  for (std::size_t k = 0; k < n; ++k) {
    D2 x(D1::variable(z[active[k]], int(k)));
    x.v[k] = D1(1.0);
    zd[active[k]] = x;
  }
  const D2 r = lumped_disturbance<D2>(model, ch, zd);
  *value = sign * r.a.a;
  gradient->resize(n);
  hessian->assign(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    (*gradient)[i] = sign * r.a.v[i];
    for (std::size_t j = 0; j < n; ++j) (*hessian)[i * n + j] = sign * r.v[i].v[j];
  }
}

std::vector<int> active_coordinates(const BoundProblem& problem, Channel ch) {
  using D = Dual<Interval, kVarCount>;
  Coordinates<D> z;
  for (int i = 0; i < kVarCount; ++i) {
    const Interval box(problem.lower[i], problem.upper[i]);
    z[i] = problem.lower[i] < problem.upper[i] ? D::variable(box, i) : D(box);
  }
  const D r = lumped_disturbance<D>(problem.model, ch, z);
  std::vector<int> active;
  for (int i = 0; i < kVarCount; ++i) {
    if (!(problem.lower[i] < problem.upper[i])) continue;
    const Interval& g = r.v[i];
    if (g.lower() != 0.0 || g.upper() != 0.0) active.push_back(i);
  }
  return active;
}

// ---------------------------------------------------------------------------
// The bound

namespace {

struct ChannelContext {
  const BoundProblem& problem;
  const BoundOptions& options;
  Clock::time_point deadline;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> ipopt;
  std::vector<IpoptSolve>* solves;
};

bool stop_requested(const BoundOptions& o) { return o.interrupt && o.interrupt->load(); }

/// Multistart for one sign: the best (sign·d_i) point found, in full coordinates.
std::vector<Coordinates<double>> multistart(ChannelContext& ctx, Channel ch, int sign, const std::vector<int>& active,
                                            const Coordinates<double>& base, SignBound* out, int* solves) {
  std::vector<Coordinates<double>> finals;
  const std::size_t n = active.size();
  if (n == 0 || ctx.options.ipopt_starts == 0) return finals;
  std::vector<double> lo(n), hi(n);
  for (std::size_t k = 0; k < n; ++k) {
    lo[k] = ctx.problem.lower[active[k]];
    hi[k] = ctx.problem.upper[active[k]];
  }
  std::seed_seq seq{ctx.options.seed, static_cast<unsigned long>(ch), static_cast<unsigned long>(sign + 1)};
  std::mt19937_64 rng(seq);
  std::vector<std::vector<double>> starts = latin_hypercube(ctx.options.ipopt_starts, lo, hi, rng);
  for (const auto& inc : ctx.options.incumbents) {
    std::vector<double> s(n);
    bool inside = true;
    for (std::size_t k = 0; k < n; ++k) {
      s[k] = inc[active[k]];
      inside = inside && s[k] >= lo[k] && s[k] <= hi[k];
    }
    if (inside) starts.push_back(std::move(s));
  }
  for (std::size_t s = 0; s < starts.size(); ++s) {
    if (stop_requested(ctx.options) || Clock::now() > ctx.deadline) break;
    Ipopt::SmartPtr<WorstCaseNlp> nlp = new WorstCaseNlp(ctx.problem.model, ch, sign, base, active, lo, hi, starts[s]);
    const Ipopt::ApplicationReturnStatus status = ctx.ipopt->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
    int iterations = 0;
    if (Ipopt::IsValid(ctx.ipopt->Statistics())) iterations = ctx.ipopt->Statistics()->IterationCount();
    ++*solves;
    double value = -kInf;
    if (!nlp->solution().empty()) {
      const Coordinates<double> z = nlp->coordinates(nlp->solution().data());
      // Ipopt searches the box; only a physical vehicle's value counts (SPEC §8).
      const bool physical = !ctx.options.physical_only || physical_inertias(z[kVarJxx], z[kVarJyy], z[kVarJzz]);
      value = physical ? sign * lumped_value(ctx.problem.model, ch, z) : -kInf;
      if (std::isfinite(value)) finals.push_back(z);
      if (value > out->ipopt_best) out->ipopt_best = value;
    }
    ctx.solves->push_back({ch, sign, int(s), status, iterations, value});
  }
  return finals;
}

ChannelBound bound_channel(ChannelContext& ctx, Channel ch, bool* interrupted) {
  const auto t0 = Clock::now();
  const BoundProblem& prob = ctx.problem;
  const BoundOptions& opt = ctx.options;
  ChannelBound cb;
  cb.channel = ch;
  cb.active = active_coordinates(prob, ch);
  const Coordinates<double> base = midpoint(prob);

  const int signs[2] = {+1, -1};
  std::vector<Coordinates<double>> ipopt_points[2];
  SignBound* sign_out[2] = {&cb.plus, &cb.minus};
  for (int s = 0; s < 2; ++s) ipopt_points[s] = multistart(ctx, ch, signs[s], cb.active, base, sign_out[s], &cb.ipopt_solves);

  // Branch and bound per sign and per term (the terms are separable).
  std::vector<int> term_active[kTermCount];
  for (int v : cb.active) term_active[int(term_of(v))].push_back(v);
  std::vector<std::unique_ptr<BoxObjective>> objectives;
  std::vector<std::unique_ptr<BranchAndBound>> bnb[2];
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kTermCount; ++k) {
      objectives.push_back(make_term_objective(prob.model, ch, LumpedTerm(k), signs[s], base, term_active[k], opt.physical_only));
      std::vector<Interval> box;
      for (int v : term_active[k]) box.emplace_back(prob.lower[v], prob.upper[v]);
      bnb[s].push_back(std::make_unique<BranchAndBound>(*objectives.back(), std::move(box)));
      auto project = [&](const Coordinates<double>& z) {
        std::vector<double> x;
        for (int v : term_active[k]) x.push_back(z[v]);
        return x;
      };
      for (const auto& z : ipopt_points[s]) bnb[s].back()->offer_point(project(z));
      for (const auto& inc : opt.incumbents) {
        bool inside = true;
        for (int v : term_active[k]) inside = inside && inc[v] >= prob.lower[v] && inc[v] <= prob.upper[v];
        if (inside) bnb[s].back()->offer_point(project(inc));
      }
    }
  }

  auto sign_lower = [&](int s) {
    double l = 0.0;
    for (const auto& b : bnb[s]) l += b->witness_value();
    return l;
  };
  auto sign_upper = [&](int s) {
    double u = 0.0;
    for (const auto& b : bnb[s]) u += b->upper();
    return u;
  };
  auto total_boxes = [&] {
    long n = 0;
    for (const auto& side : bnb)
      for (const auto& b : side) n += b->boxes();
    return n;
  };

  const double decide = opt.decide_at[ch];
  bool converged = false, decided = false, timed_out = false, exhausted = false;
  auto last_report = Clock::now();
  constexpr long kBatch = 32;
  for (;;) {
    const double lower = std::max(sign_lower(0), sign_lower(1));
    const double upper = std::max(sign_upper(0), sign_upper(1));
    if (relative_gap(lower, upper) <= opt.relative_gap) {
      converged = true;
      break;
    }
    if (std::isfinite(decide) && (upper < decide || lower > decide)) {
      decided = true;
      break;
    }
    if (stop_requested(opt)) {
      *interrupted = true;
      break;
    }
    if (Clock::now() > ctx.deadline) {
      timed_out = true;
      break;
    }
    if (total_boxes() >= opt.max_boxes) break;
    // A term's boxes that cannot lift |d_i| above the channel's lower bound
    // (known or attained) are irrelevant: offer that as a pruning bound.
    const double prune_at = std::max(lower, opt.known_lower[ch]);
    for (int s = 0; s < 2; ++s) {
      const double u = sign_upper(s);
      for (const auto& b : bnb[s]) b->offer_lower_bound(prune_at - (u - b->upper()));
    }
    // Work on the sign whose upper bound decides, on its widest term.
    const int order[2] = {sign_upper(0) >= sign_upper(1) ? 0 : 1, sign_upper(0) >= sign_upper(1) ? 1 : 0};
    BranchAndBound* next = nullptr;
    for (int s : order) {
      double widest = -1.0;
      for (const auto& b : bnb[s]) {
        if (b->exhausted()) continue;
        const double w = b->upper() - b->witness_value();
        if (w > widest) {
          widest = w;
          next = b.get();
        }
      }
      if (next) break;
    }
    if (!next) {
      exhausted = true;
      break;
    }
    next->run(kBatch);
    if (opt.progress && seconds_since(last_report) > 1.0) {
      last_report = Clock::now();
      opt.progress({ch, std::max(sign_lower(0), sign_lower(1)), std::max(sign_upper(0), sign_upper(1)),
                    total_boxes(), seconds_since(t0)});
    }
  }

  // Witnesses: the terms' witnesses combined (separable), and Ipopt's best;
  // each re-evaluated in interval arithmetic for a rigorous lower bound.
  for (int s = 0; s < 2; ++s) {
    SignBound& sb = *sign_out[s];
    sb.upper = sign_upper(s);
    Coordinates<double> combined = base;
    bool complete = true;
    for (int k = 0; k < kTermCount; ++k) {
      if (!bnb[s][std::size_t(k)]->has_witness()) {
        complete = complete && term_active[k].empty();
        continue;
      }
      const auto& w = bnb[s][std::size_t(k)]->witness();
      for (std::size_t j = 0; j < term_active[k].size(); ++j) combined[term_active[k][j]] = w[j];
    }
    std::vector<Coordinates<double>> candidates = ipopt_points[s];
    if (complete) candidates.push_back(combined);
    for (const auto& z : candidates) {
      // A witness is a physical vehicle (Ipopt searched the whole box).
      if (opt.physical_only && !physical_inertias(z[kVarJxx], z[kVarJyy], z[kVarJzz])) continue;
      const Interval v = lumped_enclosure_at(prob.model, ch, z);
      const double l = signs[s] > 0 ? v.lower() : -v.upper();
      if (std::isfinite(l) && (!sb.has_witness || l > sb.lower)) {
        sb.lower = l;
        sb.witness = z;
        sb.has_witness = true;
      }
    }
  }
  const bool plus_wins = !cb.minus.has_witness || (cb.plus.has_witness && cb.plus.lower >= cb.minus.lower);
  const SignBound& best = plus_wins ? cb.plus : cb.minus;
  cb.lower = best.lower;
  cb.witness = best.has_witness ? best.witness : base;
  cb.witness_sign = plus_wins ? 1 : -1;
  cb.upper = std::max({cb.plus.upper, cb.minus.upper, cb.lower});
  cb.gap = relative_gap(cb.lower, cb.upper);
  cb.converged = cb.gap <= opt.relative_gap;
  cb.boxes = total_boxes();
  cb.seconds = seconds_since(t0);
  const bool unbounded = !std::isfinite(cb.upper);
  cb.termination = termination_name(converged || cb.converged, decided, *interrupted, timed_out, unbounded);
  if (exhausted && !cb.converged && !unbounded) cb.termination = "resolution";  // boxes at floating-point width
  if (unbounded && !decided) cb.termination = "unbounded";
  if (opt.progress) opt.progress({ch, cb.lower, cb.upper, cb.boxes, cb.seconds});
  return cb;
}

}  // namespace

BoundSummary worst_case_bound(const BoundProblem& problem, const BoundOptions& options) {
  const auto t0 = Clock::now();
  BoundSummary summary;
  std::string why;
  if (!problem.is_valid(&why)) {
    summary.message = "invalid problem: " + why;
    return summary;
  }
  if (!options.is_valid(&why)) {
    summary.message = "invalid options: " + why;
    return summary;
  }
  for (Channel ch : problem.channels) {
    if (active_coordinates(problem, ch).size() > std::size_t(kMaxActive)) {
      summary.message = "channel " + std::string(kChannelNames[ch]) + " depends on more than 16 coordinates";
      return summary;
    }
  }
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", options.ipopt_print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", options.ipopt_tol);
  app->Options()->SetIntegerValue("max_iter", options.ipopt_max_iter);
  app->Options()->SetStringValue("hessian_approximation", "exact");
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetNumericValue("max_cpu_time", std::max(1.0, options.time_limit));
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    summary.message = "Ipopt failed to initialise";
    return summary;
  }
  ChannelContext ctx{problem, options,
                     t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_limit)),
                     app, &summary.ipopt};
  for (Channel ch : problem.channels) {
    bool interrupted = false;
    summary.channels.push_back(bound_channel(ctx, ch, &interrupted));
    if (interrupted) {
      summary.interrupted = true;
      break;
    }
  }
  summary.seconds = seconds_since(t0);
  summary.message = summary.interrupted ? "interrupted; brackets so far are rigorous but wider" : "ok";
  return summary;
}

std::string BoundSummary::brief_report() const {
  std::ostringstream o;
  char line[256];
  for (const auto& c : channels) {
    std::snprintf(line, sizeof line, "%-5s d+ in [%.9g, %.9g]  gap %.2e  boxes %ld  ipopt %d  %.3f s  (%s)\n",
                  std::string(kChannelNames[c.channel]).c_str(), c.lower, c.upper, c.gap, c.boxes, c.ipopt_solves,
                  c.seconds, c.termination.c_str());
    o << line;
  }
  o << "total " << seconds << " s" << (interrupted ? " (interrupted)" : "") << "\n";
  return o.str();
}

}  // namespace qcd::verify
