#pragma once
// What the files of verify/certify/ share: not part of the interface
// (verify/certify.hpp is). The d⁺ cache's implementation, the box↔bound
// coordinate helpers, and the k-inequality refinement check_box calls.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

#include "verify/branch_and_bound.hpp"
#include "verify/certify.hpp"
#include "verify/interval.hpp"

namespace qcd::verify {
namespace detail {

using Clock = std::chrono::steady_clock;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// The bound coordinate of box parameter j (−1 for kf, which has none).
constexpr int var_of(int j) { return bound_var(kBoxParams[static_cast<std::size_t>(j)]); }

/// Whether parameter j enters any inequality (kf does not: SPEC §8's d_i and β_i do not depend on it).
inline bool enters(int j) { return var_of(j) >= 0; }

/// A_sn and the gust peak set the range [0, value] of a coordinate (argument (d)).
inline bool is_range_param(int j) { return j == kPASn || j == kPWind; }

inline bool stop_requested(const CertifyOptions& o) { return o.interrupt && o.interrupt->load(); }

inline Coordinates<double> midpoint_of(const BoundProblem& p) {
  Coordinates<double> z;
  for (int i = 0; i < kVarCount; ++i) z[i] = p.lower[i] == p.upper[i] ? p.lower[i] : 0.5 * (p.lower[i] + p.upper[i]);
  return z;
}

inline void combine(Label* acc, Label l) {
  if (*acc == Label::violated || l == Label::violated) *acc = Label::violated;
  else if (*acc == Label::undecided || l == Label::undecided) *acc = Label::undecided;
}

/// The smallest |x| over an interval.
inline double mignitude(const Interval& v) { return v.lower() > 0.0 ? v.lower() : v.upper() < 0.0 ? -v.upper() : 0.0; }

inline double relative_gap(double lower, double upper) {
  if (upper <= lower) return 0.0;
  if (!std::isfinite(upper) || !std::isfinite(lower)) return kInf;
  return (upper - lower) / std::max(std::abs(lower), 1e-300);
}


}  // namespace detail

// The files of verify/certify/ use these helpers unqualified (this header is private to them).
using namespace detail;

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
    std::uint32_t id = 0;   // its place in by_id (creation order: the same on every rank)
    long refined_at = 0;    // the channel's refinement count (Impl::refinements) after its last refinement
    double upper() const { return bnb->upper(); }
    double lower() const { return bnb->witness_value(); }
  };
  using Key = std::tuple<int, int, int, std::vector<double>>;
  /// Per channel, numbered in creation order (by_id), so that a check made
  /// ahead of its turn can name the entries it read.
  std::array<std::map<Key, std::unique_ptr<Entry>>, kChannelCount> entries;
  std::array<std::vector<Entry*>, kChannelCount> by_id;
  std::array<long, kChannelCount> checks{};
  std::array<long, kChannelCount> refinements{};  // per channel: refinements of any of its entries so far
  bool responsive = true;  // a refinement stops at an interrupt or the deadline (one process only)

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
  std::atomic<bool> cut_short{false};  // a refinement stopped by interrupt or the deadline

  long total_entries() const {
    long n = 0;
    for (const auto& m : entries) n += long(m.size());
    return n;
  }
  long total_boxes() const {
    long n = 0;
    for (const auto& m : entries)
      for (const auto& [k, e] : m) n += e->bnb->boxes();
    return n;
  }
  long total_checks() const {
    long n = 0;
    for (long c : checks) n += c;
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
    const BoundProblem root = o.problem_over(o.box);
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
  /// Without `create`, nullptr when the entry does not exist yet.
  Entry* entry(const CertifyOptions& o, Channel ch, LumpedTerm term, int sign, const ParamBox& box,
               const std::vector<std::pair<int, double>>& values, bool create = true) {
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
    auto& channel_entries = entries[std::size_t(ch)];
    auto it = channel_entries.find(k);
    if (it != channel_entries.end()) return it->second.get();
    if (!create) return nullptr;
    auto e = std::make_unique<Entry>();
    e->model = o.envelope.model;
    e->vertex = values;
    BoundProblem p = o.problem_over(vb);
    p.channels = {ch};
    for (int v : active_coordinates(p, ch))
      if (term_of(v) == term) e->active.push_back(v);
    e->objective = make_term_objective(e->model, ch, term, sign, midpoint_of(p), e->active);
    std::vector<Interval> root;
    for (int v : e->active) root.emplace_back(p.lower[v], p.upper[v]);
    e->bnb = std::make_unique<BranchAndBound>(*e->objective, std::move(root));
    Entry* out = e.get();
    out->id = std::uint32_t(by_id[std::size_t(ch)].size());
    by_id[std::size_t(ch)].push_back(out);
    channel_entries.emplace(std::move(k), std::move(e));
    return out;
  }
};

DplusCache::Impl& cache_impl(DplusCache& cache);

namespace detail {

using Entry = DplusCache::Impl::Entry;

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

/// The outcome of refining d⁺_i(B) against the k inequality.
struct KDecision {
  Label label = Label::undecided;
  double lower = 0.0, upper = kInf;  ///< rigorous bracket of d⁺_i(B)
  Candidate witness;                 ///< attains `lower`
};

/// k·β(p) in double and its rigorous upper bound.
std::pair<double, double> k_beta(const CertGains& g, Channel ch, const ParamPoint& p);

/// A check made ahead of its turn, against the sub-searches as they stand
/// (read only, so many run at once): `valid` when it needed no sub-search
/// that does not exist yet and no refinement, with the entries it read.
struct Speculation {
  bool valid = true;
  std::vector<std::uint32_t> entries;
};

/// Creates the sub-searches refine_k(ch, box) reads that do not exist yet.
/// A sub-search starts from its root whenever it is created, so creating it
/// early changes no result; it only lets checks made ahead find it.
void create_entries(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& cache);

/// Refines d⁺_i(B) until the k inequality k·β > d⁺ is decided against
/// `threshold` (DplusMode::decide) or the bracket is tight (DplusMode::tight).
/// With `ahead`, changes nothing and gives up (ahead->valid = false) where
/// it would create or refine a sub-search.
KDecision refine_k(const CertifyOptions& o, Channel ch, const ParamBox& box, DplusCache::Impl& cache, DplusMode mode,
                   double threshold, Speculation* ahead = nullptr);

/// A box's label over the selected forms together.
Label selected_label(const CertifyOptions& o, const std::array<Label, kFormCount>& form_label);

/// Why a run of box checks stopped (bits, OR-ed over the ranks).
inline constexpr unsigned kStopInterrupt = 1u, kStopTimeLimit = 2u;

/// A box to check: `skip` for one that is not checked (no vehicle in it).
struct BoxTask {
  const ParamBox* box;
  const std::vector<std::array<bool, 2>>* proved;
  bool skip = false;
};

/// The checks of the first boxes of `tasks` (all of them unless stopped):
/// a skipped task's box is a default CertBox.
struct BoxRun {
  std::vector<CertBox> boxes;
  bool interrupted = false, timed_out = false;  ///< on some rank
};

/// Checks a run of boxes as if one after the other, in order, sharing the
/// sub-searches: box i sees them as boxes 0..i−1 left them. In one process
/// (unless o.check_ahead) each channel's boxes run in turn on one of
/// o.threads threads. Otherwise every box's channels are checked ahead of
/// their turn against the sub-searches as they stand — shared out over
/// o.threads threads and the MPI ranks (distributed_for: every rank receives
/// every result). Then, in order, a check made ahead is stale when a
/// sub-search it read has been refined since; one that is not is kept, or,
/// if it gave up where it would refine, made in turn (it refines, on every
/// rank alike); a stale one is checked ahead again, with every later stale
/// one. So the result has the same bits as checking box after box, for any
/// threads and ranks, and only the checks that refine run one at a time.
/// `stop` is asked before each box is checked ahead and returns
/// kStop* bits; the run ends at the first box that some rank did not check
/// (an interrupt ends it too). Without `stop` every box is checked (an
/// interrupt only cuts refinements short).
BoxRun check_boxes(const CertifyOptions& o, const std::vector<BoxTask>& tasks, DplusCache::Impl& cache, DplusMode mode,
                   const std::function<unsigned()>& stop);

}  // namespace detail
}  // namespace qcd::verify
