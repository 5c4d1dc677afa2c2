#pragma once
/// Worst-case disturbance bounds d⁺_i = sup |d_i| over a box (SPEC §8): a
/// local maximisation with Ipopt from a seeded multistart gives witnessed
/// lower bounds, an interval branch-and-bound the rigorous upper bound.
/// Options in, Summary out (STYLE, Ceres):
///
///   BoundSummary s = worst_case_bound(problem, options);
///
/// The plant of these bounds is the Euler channel model of SPEC §2 with its
/// inputs u as applied (no actuator state: the speed lag only shapes Ω̄, which
/// the controller measures, and a motor lag is not part of d⁺; simulations
/// that check the bound fly the case's plant with its lag).
///
/// Both signs are maximised (sup d_i and sup −d_i); d⁺_i is the larger.
/// Ipopt solves run strictly one at a time (Ipopt 3.11 with MUMPS is not
/// thread-safe); call worst_case_bound from one thread at a time.
#include <array>
#include <atomic>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <coin/IpReturnCodes.hpp>

#include "core/state_envelope.hpp"
#include "core/status.hpp"
#include "core/params.hpp"
#include "core/state.hpp"
#include "verify/branch_and_bound.hpp"
#include "verify/interval.hpp"
#include "verify/lumped_disturbance.hpp"

namespace qcd::verify {

/// The box of coordinates (t, amplitudes, states, inputs, Ω̄, parameters) and
/// the model. A coordinate with lower == upper is fixed at that value.
struct BoundProblem {
  LumpedModel model;                        ///< nominal vehicle p̂, wind direction
  std::array<double, kVarCount> lower{};    ///< box, indexed by BoundVar
  std::array<double, kVarCount> upper{};
  std::vector<Channel> channels = {kChPhi, kChTheta, kChPsi, kChZ, kChX, kChY};

  /// Every coordinate fixed: t ∈ [0, horizon], amplitudes s_en = A_ae = 1,
  /// no noise, no wind, states, inputs and Ω̄ at 0, parameters at nominal.
  static BoundProblem with_nominal(const QuadParams& nominal, double horizon);
  /// Sets a coordinate's range (lower == upper fixes it).
  void set(BoundVar var, double lo, double hi) {
    lower[var] = lo;
    upper[var] = hi;
  }
  /// Finite, lower ≤ upper, t ≥ 0 with a horizon > 0, physical parameters
  /// (m, J, l > 0; Jr ≥ 0), |φ|, |θ| < π/2, noise ≥ 0, at least one channel.
  bool is_valid(std::string* error) const;
};

/// One Ipopt solve of the multistart.
struct IpoptSolve {
  Channel channel;
  int sign;                             ///< +1: max d_i, −1: max −d_i
  int start;                            ///< index in the multistart
  Ipopt::ApplicationReturnStatus status;
  int iterations;
  double value;                         ///< sign·d_i at the returned point
};

/// Progress of a running bound (for stderr).
struct BoundProgress {
  Channel channel;
  double lower, upper;
  long boxes;
  double seconds;
};

struct BoundOptions {
  double relative_gap = 1e-3;      ///< stop when (upper − lower) ≤ gap·|lower|
  /// Search only physical vehicles: where the box ranges over inertias, the
  /// part satisfying the triangle inequalities (SPEC §8; witnesses are
  /// physical). false: the whole box, what a paving's vertex argument bounds.
  bool physical_only = true;
  long max_boxes = 2'000'000;      ///< per channel
  double time_limit = 300.0;       ///< seconds, the whole call
  int ipopt_starts = 8;            ///< multistart points per channel and sign
  double ipopt_tol = 1e-9;
  int ipopt_max_iter = 200;
  int ipopt_print_level = 0;
  unsigned long seed = 1;          ///< seeds the Latin-hypercube starts

  /// Points known from earlier runs (e.g. the witnesses of a parent box in
  /// a paving, issue 8): those inside the box start Ipopt and seed the
  /// incumbents.
  std::vector<std::array<double, kVarCount>> incumbents;
  /// A lower bound on d⁺_i known to hold for this box (−inf: none); prunes.
  std::array<double, kChannelCount> known_lower;
  /// Optional per-channel decision threshold (NaN: none): stop a channel as
  /// soon as upper < threshold (proved below) or lower > threshold (a
  /// witness above) — what a certificate of k > d⁺/β needs.
  std::array<double, kChannelCount> decide_at;

  /// Set (e.g. by a SIGINT handler) to stop early; the summary keeps the
  /// brackets reached, marked interrupted.
  const std::atomic<bool>* interrupt = nullptr;
  /// Called about once a second and at the end of each channel.
  std::function<void(const BoundProgress&)> progress;

  BoundOptions() {
    known_lower.fill(-std::numeric_limits<double>::infinity());
    decide_at.fill(std::numeric_limits<double>::quiet_NaN());
  }
  bool is_valid(std::string* error) const;
};

/// The bracket of one sign of one channel.
struct SignBound {
  double lower = -std::numeric_limits<double>::infinity();  ///< rigorous, at `witness`
  double upper = std::numeric_limits<double>::infinity();   ///< rigorous
  std::array<double, kVarCount> witness{};
  bool has_witness = false;
  double ipopt_best = -std::numeric_limits<double>::infinity();  ///< best sign·d_i Ipopt returned (double)
};

/// d⁺_i for one channel.
struct ChannelBound {
  Channel channel = kChPhi;
  double lower = 0.0;        ///< rigorous lower bound of d⁺_i = sup |d_i|, attained at witness
  double upper = 0.0;        ///< rigorous upper bound
  double gap = 0.0;          ///< (upper − lower)/|lower| (0 when upper == lower)
  std::array<double, kVarCount> witness{};
  int witness_sign = 1;      ///< d_i(witness) = witness_sign·lower (about)
  SignBound plus, minus;
  std::vector<int> active;   ///< coordinates d_i depends on (BoundVar)
  long boxes = 0;
  double seconds = 0.0;
  int ipopt_solves = 0;
  bool converged = false;    ///< gap reached
  std::string termination;   ///< "gap", "decided", "max_boxes", "time_limit", "interrupted", "unbounded"
};

struct BoundSummary {
  std::vector<ChannelBound> channels;
  std::vector<IpoptSolve> ipopt;   ///< every solve, in order
  bool interrupted = false;
  double seconds = 0.0;
  std::string message;
  /// One line per channel: [lower, upper], gap, boxes, seconds.
  std::string brief_report() const;
  /// The common status (core/status.hpp); each channel's `termination` says why its search ended.
  Termination status() const {
    if (channels.empty() && !message.empty()) return Termination::invalid_options;
    if (interrupted) return Termination::interrupted;
    for (const auto& c : channels)
      if (c.termination == "time_limit") return Termination::out_of_budget;
    return Termination::completed;
  }
};

/// Brackets d⁺_i for each channel of the problem. Invalid problem or
/// options: message set, no channels (never throws for them).
BoundSummary worst_case_bound(const BoundProblem& problem, const BoundOptions& options);

/// X × U of a problem: its state and input coordinates' ranges.
StateEnvelope state_envelope(const BoundProblem& problem);

/// The coordinates d_i of channel ch actually depends on among the box's
/// non-fixed ones (structural zeros of the interval gradient over the box).
std::vector<int> active_coordinates(const BoundProblem& problem, Channel ch);

/// The objective sign·(one separable term of d_i) of the coordinates
/// `active` (the others held at `base`) that worst_case_bound's
/// branch-and-bound maximises, exposed so that a paving (verify/certify/dplus_cache.cpp)
/// can keep one resumable search per sub-problem. `model` must outlive it.
/// `physical`: only points satisfying the inertia triangle inequalities count
/// (where `active` ranges over an inertia).
std::unique_ptr<BoxObjective> make_term_objective(const LumpedModel& model, Channel ch, LumpedTerm term, int sign,
                                                  const Coordinates<double>& base, std::vector<int> active,
                                                  bool physical = false);

/// d_i at a point, in double.
double lumped_value(const LumpedModel& model, Channel ch, const Coordinates<double>& z);
/// d_i at a point, enclosed in interval arithmetic.
Interval lumped_enclosure_at(const LumpedModel& model, Channel ch, const Coordinates<double>& z);

/// Gradient and Hessian of sign·d_i with respect to the coordinates `active`
/// at z, by forward-over-forward differentiation (what Ipopt gets).
void lumped_derivatives(const LumpedModel& model, Channel ch, int sign, const std::vector<int>& active,
                        const Coordinates<double>& z, double* value, std::vector<double>* gradient,
                        std::vector<double>* hessian /* row-major n×n */);

}  // namespace qcd::verify
