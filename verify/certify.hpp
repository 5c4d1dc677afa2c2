#pragma once
/// Certification of SPEC §8's stability inequalities over a parameter box:
/// a paving by branch-and-bound, robustness margins by bisection, and the
/// points a falsification pass simulates. Options in, Certificate out:
///
///   Certificate c = certify(options);
///
/// Per channel i, with β_i(p) (βφ = l/Jxx, βθ = l/Jyy, βψ = 1/Jzz, β = 1 for
/// z, x, y) and the gains λ_i, k_i, kd_i of the controller:
///  - seed λ form:  λ_i > 1/(β_i(p)·kd_i) for every p in the box;
///  - seed k form:  k_i > d⁺_i(B)/β_i(p), i.e. k_i·min_B β_i > d⁺_i(B);
///  - energy form:  the same k inequality with any λ_i > 0 (V = ½kdβλs² + ½ṡ²).
/// d⁺_i(B), the sup of |d_i| over the case's (t, x, u) envelope and p ∈ B, is
/// bracketed rigorously by the interval branch-and-bound of verify/bound.hpp
/// (see DplusCache below for how it is assembled). A box is `holds` when every selected
/// inequality is proved on all of B by interval evaluation (outward
/// rounding), `violated` when a witness point p ∈ B fails one (checked in
/// double: for k, a point z of the (t, x, u, p) box with |d_i(z)| ≥ k_i·β_i(p)),
/// `undecided` otherwise; undecided boxes are bisected along their widest
/// relative dimension until the width limit.
///
/// Reuse across boxes (DplusCache): d_i is the sum of three terms on disjoint
/// coordinates and disjoint parameters (periodic: s_en, A_ae; noise: A_sn;
/// plant: m, J, l, Jr, wind), and for fixed (t, x, u) each term is monotone
/// in each parameter separately, so sup over a box of parameters is the
/// largest of the sups at the box's vertices (proof at the top of
/// certify/dplus_cache.cpp). d⁺_i(B) is therefore assembled from one resumable interval
/// branch-and-bound per (channel, term, sign, vertex of that term's
/// parameters); a vertex is shared by the neighbouring boxes of a paving and
/// its search resumes where it stopped, so no sub-result is computed twice.
/// Ipopt is not used: the branch-and-bound's box centres are the witnesses,
/// which keeps the paving deterministic. The paving goes breadth first, a
/// level of boxes at a time. In one process a channel's sub-searches are
/// its own, so the channels are checked side by side (`threads`), each
/// channel's boxes in turn. Under MPI a level's boxes are checked ahead of
/// their turn on all ranks, then each check whose sub-searches have not
/// been refined since is kept, in order (most: a level refines few), and the
/// others are made again. Either way the result has the same bits as
/// checking box after box, for any number of threads and ranks. An inequality
/// proved on a box holds on its children (β_i's minimum and d⁺_i are
/// monotone in the box), so children skip it.
///
/// Stopping is deterministic: the paving stops at the width limit or at
/// max_boxes boxes examined, each d⁺ sub-search at bound.max_boxes boxes.
/// time_limit is only a safety net: reaching it marks the result partial.
#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/param_registry.hpp"
#include "core/state.hpp"
#include "verify/bound.hpp"

namespace qcd::verify {

/// The coordinates of a certificate box, in this order: parameters of the
/// one registry (core/param_registry.hpp), which gives their names, units
/// and signs.
inline constexpr std::array<Param, 11> kBoxParams = {Param::m,  Param::Jxx,  Param::Jyy,  Param::Jzz,
                                                     Param::l,  Param::Jr,   Param::kf,   Param::s_en,
                                                     Param::A_ae, Param::A_sn, Param::wind};
inline constexpr int kParamCount = int(kBoxParams.size());
/// The index of a registry parameter in a box point, −1 when boxes have none.
constexpr int box_index(Param p) {
  for (int j = 0; j < kParamCount; ++j)
    if (kBoxParams[static_cast<std::size_t>(j)] == p) return j;
  return -1;
}
/// Short names of those indices (kPM = box_index(Param::m), …).
inline constexpr int kPM = box_index(Param::m), kPJxx = box_index(Param::Jxx), kPJyy = box_index(Param::Jyy),
                     kPJzz = box_index(Param::Jzz), kPL = box_index(Param::l), kPJr = box_index(Param::Jr),
                     kPKf = box_index(Param::kf), kPSEn = box_index(Param::s_en), kPAAe = box_index(Param::A_ae),
                     kPASn = box_index(Param::A_sn), kPWind = box_index(Param::wind);
namespace detail {
template <class F>
constexpr std::array<std::string_view, kParamCount> box_texts(F f) {
  std::array<std::string_view, kParamCount> a{};
  for (int j = 0; j < kParamCount; ++j) a[static_cast<std::size_t>(j)] = f(kBoxParams[static_cast<std::size_t>(j)]);
  return a;
}
}  // namespace detail
/// The registry's names and units of the box coordinates.
inline constexpr std::array<std::string_view, kParamCount> kParamNames =
    detail::box_texts([](Param p) { return param_name(p); });
inline constexpr std::array<std::string_view, kParamCount> kParamUnits =
    detail::box_texts([](Param p) { return param_unit(p); });
/// Index of a parameter name in a box point, −1 when unknown.
int param_index(std::string_view name);

using ParamPoint = std::array<double, kParamCount>;

/// A box of parameters (lower == upper: fixed).
struct ParamBox {
  ParamPoint lower{}, upper{};
  double volume_fraction(const ParamBox& root) const;  ///< product over the root's free dimensions
  bool contains(const ParamPoint& p) const;
  ParamPoint midpoint() const;
};

/// `infeasible`: a leaf that holds no physical vehicle (the inertia triangle
/// inequalities Jxx + Jyy ≥ Jzz and its companions fail on all of it, SPEC
/// §8); such leaves are in no volume and no verdict.
enum class Label { holds, violated, undecided, infeasible };
std::string_view label_name(Label l);

/// How the inertia triangle inequalities (with params.cpp's relative slack)
/// meet a box: on all of it, on part of it, or nowhere.
using qcd::Feasibility;
Feasibility inertia_feasibility(const ParamBox& box);
bool inertia_feasible(const ParamPoint& p);

/// The gains that enter SPEC §8, per channel.
struct CertGains {
  double lambda = 0.0, k = 0.0, kd = 1.0;
};

/// β_i(p) in double and enclosed over a box.
double channel_beta(Channel ch, const ParamPoint& p);
Interval channel_beta(Channel ch, const ParamBox& b);
/// The point of the box where β_i is smallest (β is monotone in l and J).
ParamPoint beta_minimiser(Channel ch, const ParamBox& b);

/// One inequality of one channel on one box.
struct InequalityCheck {
  Label label = Label::undecided;
  double lhs = 0.0;  ///< λ (λ form) or k·min β (k forms): proved side
  double rhs = 0.0;  ///< upper bound of 1/(β kd), or of d⁺ (what lhs must exceed)
  bool skipped = false;  ///< proved on an ancestor box
};

struct ChannelCheck {
  Channel channel = kChPhi;
  InequalityCheck lambda;  ///< seed λ form
  bool lambda_fails_everywhere = false;  ///< λ ≤ 1/(β kd) on all of the box (interval proof)
  bool k_fails_everywhere = false;       ///< k β(p) ≤ d⁺(p) on all of the box (interval proof at the witness's t, x, u)
  InequalityCheck k;       ///< k > d⁺/β (seed k form; with λ > 0 the energy form)
  double dplus_lower = 0.0, dplus_upper = 0.0;  ///< bracket of d⁺_i(B) (NaN when not computed)
  /// The ultimate bound (β k + d⁺)/(β λ) of |s| over the box (upper).
  double ultimate_bound = 0.0;
  std::array<double, kVarCount> dplus_witness{};  ///< where |d_i| reached dplus_lower
  bool has_dplus_witness = false;
};

/// A violated inequality at a point.
struct Witness {
  ParamPoint point{};
  Channel channel = kChPhi;
  std::string inequality;   ///< "lambda" (seed), "lambda_positive" (energy) or "k"
  int form = 0;             ///< Form that it violates
  double lhs = 0.0, rhs = 0.0;  ///< at the point, in double: lhs ≤ rhs is the violation
  std::array<double, kVarCount> coordinates{};  ///< for k: the (t, x, u, p) point attaining |d_i| = rhs
};

/// The two inequality sets of SPEC §8.
enum Form : int { kFormSeed = 0, kFormEnergy = 1, kFormCount = 2 };
inline constexpr std::array<std::string_view, kFormCount> kFormNames = {"seed", "energy"};

struct CertBox {
  ParamBox box;
  Label label = Label::undecided;                  ///< over the selected forms together
  std::array<Label, kFormCount> form_label{Label::undecided, Label::undecided};
  std::vector<ChannelCheck> channels;
  std::vector<Witness> witnesses;                  ///< one per violated form (Witness::form)
  /// A selected inequality fails on the whole box (else a violated box is
  /// split further, so that the paving converges to the boundary).
  bool wholly_violated = false;
  std::array<bool, kFormCount> form_wholly_violated{false, false};
  /// Whether the paving should split this box: some selected form is
  /// undecided, or violated without a proof on the whole box.
  bool unresolved(bool seed_form, bool energy_form) const;
  int depth = 0;
};

/// Sub-results of d⁺ kept across the boxes of a paving and across the
/// certifications of a margin bisection (one envelope per cache: using it
/// with another envelope throws std::logic_error).
class DplusCache {
 public:
  DplusCache();
  ~DplusCache();
  DplusCache(const DplusCache&) = delete;
  DplusCache& operator=(const DplusCache&) = delete;
  long entries() const;  ///< sub-searches (channel, term, sign, vertex) created
  long boxes() const;    ///< branch-and-bound boxes evaluated over all of them
  long checks() const;   ///< d⁺ brackets assembled (one per channel and box checked)

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  friend Impl& cache_impl(DplusCache& cache);  // verify/certify/dplus_cache.cpp
};

struct CertifyProgress {
  long boxes;
  double holds, violated, undecided;  ///< volume fractions decided so far (selected forms)
  double seconds;
};

struct CertifyOptions {
  /// The (t, x, u) envelope, amplitudes and nominal vehicle p̂ for d⁺; its
  /// parameter coordinates are replaced box by box.
  BoundProblem envelope;
  std::array<CertGains, kChannelCount> gains{};
  std::vector<Channel> channels = {kChPhi, kChTheta, kChPsi, kChZ, kChX, kChY};
  ParamBox box;              ///< the box P
  bool seed_form = true;     ///< check λ > 1/(βkd) and k > d⁺/β
  bool energy_form = true;   ///< check k > d⁺/β with λ > 0
  double width_limit = 1.0 / 64;  ///< relative (to P) width below which boxes are not split
  long max_boxes = 2000;     ///< boxes examined (the deterministic budget of the paving)
  /// For each d⁺: relative_gap (a bracket this tight is final) and max_boxes
  /// (branch-and-bound boxes per sub-search); Ipopt, seed and time_limit are
  /// not used by the certifier.
  BoundOptions bound;
  double time_limit = 600.0; ///< seconds: a safety net only (the result is then partial)
  /// Threads of the paving (the result has the same bits for any count):
  /// in one process the channels are checked side by side, each channel's
  /// boxes in turn; under MPI the boxes are checked ahead of their turn.
  int threads = 1;
  /// Check boxes ahead of their turn in one process too (what the MPI
  /// ranks do; for tests and benchmarks: the same result, more work).
  bool check_ahead = false;
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const CertifyProgress&)> progress;

  bool is_valid(std::string* error) const;
  /// The nominal point p̂ (vehicle and the envelope's amplitudes).
  ParamPoint nominal() const;
  /// The envelope with a box's parameters set (the noise term over
  /// [0, A_sn] and the gust speed over [0, peak]: sup |d| is monotone in
  /// both): what d⁺ over that box is taken over.
  BoundProblem problem_over(const ParamBox& b) const;
};

struct Certificate {
  Label verdict = Label::undecided;            ///< over the selected forms
  std::array<Label, kFormCount> form_verdict{Label::undecided, Label::undecided};
  std::vector<CertBox> boxes;   ///< leaves of the paving
  /// Volume fraction of P's physical part per label: [seed, energy, selected][holds, violated, undecided],
  /// summed exactly from the leaves' depths (a leaf of depth d is 2^-d of P); each triple adds to exactly 1
  /// in double, holds + violated first (the last nonzero one is what the others leave).
  std::array<std::array<double, 3>, 3> volume{};
  /// Fraction of P in leaves that hold no physical vehicle (infeasible
  /// leaves; a lower bound on the impossible part: a leaf that is partly
  /// physical counts as physical).
  double volume_infeasible = 0.0;
  /// Volume fraction not resolved to the width limit: undecided leaves plus
  /// violated leaves not proved violated on their whole box (the boundary layer).
  double volume_unresolved = 0.0;
  long boxes_examined = 0;
  long bound_calls = 0;         ///< d⁺ brackets assembled (channel × box)
  long bound_entries = 0;       ///< d⁺ sub-searches created (DplusCache::entries, this call)
  long bound_boxes = 0;         ///< branch-and-bound boxes evaluated (this call)
  double seconds = 0.0;
  bool partial = false;         ///< interrupted, out of time, or out of the box budget with boxes left
  bool timed_out = false;       ///< the time_limit safety net fired
  std::string message;
  /// Nominal-point checks: per channel, at the box's nominal point.
  std::string brief_report() const;
  /// The common status (core/status.hpp); `verdict` is the certificate's answer.
  Termination status() const {
    if (message.rfind("invalid", 0) == 0) return Termination::invalid_options;
    if (message.rfind("interrupted", 0) == 0) return Termination::interrupted;
    return partial || timed_out ? Termination::out_of_budget : Termination::completed;
  }
};

/// Paves options.box. Invalid options: message set, no boxes. With a cache,
/// its sub-results are reused and extended (else a fresh one is used).
Certificate certify(const CertifyOptions& options, DplusCache* cache = nullptr);

/// How far a d⁺ bracket is refined: until the k inequality is decided, or
/// until its relative gap reaches options.bound.relative_gap (the nominal
/// point's table).
enum class DplusMode { decide, tight };

/// The check of one box (no splitting); `proved` marks inequalities already
/// proved on an ancestor (per channel: λ, k).
CertBox check_box(const CertifyOptions& options, const ParamBox& box, const std::vector<std::array<bool, 2>>& proved,
                  DplusCache& cache, DplusMode mode = DplusMode::decide);

/// d⁺_i(B) as the largest of the vertex sups (the argument of certify/dplus_cache.cpp),
/// as a rigorous bracket: [lower, upper] with lower attained at `witness`.
struct DplusBracket {
  double lower = 0.0, upper = 0.0;
  std::array<double, kVarCount> witness{};
  ParamPoint point{};  ///< the witness's parameters (a point of the box)
};
DplusBracket dplus_on_box(const CertifyOptions& options, Channel ch, const ParamBox& box, DplusCache& cache);

/// Largest δ in [0, delta_max] such that nominal·[1−δ, 1+δ] over `which`
/// (the others at nominal) pave as `holds`, by bisection to `tolerance`.
struct MarginResult {
  double delta = 0.0;        ///< certified (lower end of the final bracket)
  double delta_upper = 0.0;  ///< smallest δ tried that did not certify (delta_max when all did)
  bool saturated = false;    ///< delta_max itself certified
  int steps = 0;
  ParamBox box;              ///< the certified box at delta
};
MarginResult certify_margin(const CertifyOptions& options, const std::vector<int>& which, double delta_max,
                            double tolerance, DplusCache* cache = nullptr);

/// The box nominal·[1−δ, 1+δ] over `which` (others at nominal).
ParamBox scaled_box(const ParamPoint& nominal, const std::vector<int>& which, double delta);

/// Corners of the box's free dimensions (up to 2^10), then `count` points of
/// the Sobol sequence (boost::random::sobol) moved by a seeded Cranley–Patterson shift.
std::vector<ParamPoint> falsification_points(const ParamBox& box, int count, unsigned long seed);

}  // namespace qcd::verify
