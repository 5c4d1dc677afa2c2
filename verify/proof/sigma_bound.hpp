#pragma once
/// SPEC §13 item 1: the σ bound of one channel, enclosed rigorously.
///
/// The first-order reaching form of every law closes to
///   σ̇ = −c·σ − K·ψ(σ/Φ) − kd·d,   c = kd·β·λ, K = kd·β·k, |kd·d| ≤ D,
/// and by comparison |σ(t)| ≤ σ̄(t) with the scalar monotone ODE
///   σ̄' = F(σ̄) = −c·σ̄ − K·ψ(σ̄/Φ) + D,   σ̄(0) = σ0 ≥ |σ(0)|.
/// F is strictly decreasing (c > 0, ψ nondecreasing), so σ̄ moves
/// monotonically towards the unique root σ∞ of F and never crosses it.
///
/// Over a box of gains and vehicles pass c, K, Φ, D as intervals: σ̄ grows
/// when c or K shrink and when Φ or D grow (each is a comparison argument:
/// F grows pointwise on σ ≥ 0), so the bound is computed at the corner
/// (c.lower, K.lower, Φ.upper, D.upper) and σ∞ is the hull of both corners.
///
///   SigmaBound b = sigma_bound(options);
///   b.upper(t), b.time_to_reach(level), b.sigma_inf.value
#include <string>
#include <vector>

#include "core/controllers/controller.hpp"
#include "verify/interval.hpp"

namespace qcd::verify::proof {

/// The constants of one channel's σ equation (SPEC §13 item 1), intervals so
/// that a box of parameters can be passed.
struct SigmaEquation {
  Switching switching = Switching::tanh;
  Interval c{1.0};               ///< kd·β·λ (1/s)
  Interval K{0.0};               ///< kd·β·k (units of σ per s)
  Interval boundary_layer{0.1};  ///< Φ (units of σ)
  Interval drive{0.0};           ///< D = kd·d⁺ (units of σ per s)
  /// sat or tanh, every end finite, c > 0, K ≥ 0, Φ > 0, D ≥ 0; otherwise
  /// the reason (the first that fails) in *error.
  bool is_valid(std::string* error) const;
};

/// The constants of SPEC §13 item 1 from a law's gains: c = kd·β·λ,
/// K = kd·β·k, D = kd·d⁺ (SMC-BS has kd = 1: s = ė + ηe, ṡ = −βλs − βk ψ − d).
/// The reaching form must be the first-order one for PFOID-SMC-BS; the
/// caller checks that (SPEC §13 scope).
SigmaEquation sigma_equation(ControllerType type, const ChannelGains<double>& gains, Switching switching,
                             double boundary_layer, const Interval& beta, const Interval& d_plus);

/// σ∞: the root of c·σ + K·ψ(σ/Φ) = D, or why there is none.
struct SigmaInf {
  bool covered = false;
  Interval value{0.0};  ///< encloses σ∞ for every point of the intervals (when covered)
  std::string reason;   ///< when not covered
};

/// σ∞ enclosed with outward rounding: sat by its closed form
/// (σ∞ = D/(c + K/Φ) when that is ≤ Φ, else (D − K)/c), tanh by interval
/// bisection keeping c·lo + K·tanh(lo/Φ) − D ≤ 0 ≤ the same at hi, both
/// certified by interval evaluation (h is increasing, so the root lies between).
SigmaInf sigma_inf(const SigmaEquation& eq);

struct SigmaBoundOptions {
  SigmaEquation equation;
  double sigma0 = 0.0;  ///< σ̄(0) ≥ |σ(0)|
  /// Levels: each step moves the bound by this fraction of its distance to
  /// σ∞'s upper end (the piecewise-constant form is within about this
  /// fraction of the exact σ̄ on the transient).
  double level_ratio = 1.0 / 1024.0;
  /// The last step goes to σ∞'s upper end once the bound is within
  /// relative_tolerance·(σ∞ + Φ) of it.
  double relative_tolerance = 1e-10;
  long max_segments = 200000;
  bool is_valid(std::string* error) const;
};

/// One step of the bound: on [t0, t1] σ̄ ≤ upper, and more tightly by the
/// comparison solution y(τ) = rest + (start − rest)·e^{−rate·τ} (the linear
/// ODE whose ψ is a line below ψ between start and level_end):
///  * falling (σ0 above σ∞): upper = start, σ̄(t) ≤ max(level_end, y(t − t0)),
///    and σ̄ ≤ level_end from t1 on;
///  * rising (σ0 below σ∞): upper = level_end, σ̄(t) ≤ min(level_end, y(t − t0)).
struct SigmaSegment {
  double t0 = 0.0, t1 = 0.0;
  double upper = 0.0;      ///< σ̄ ≤ upper on [t0, t1]
  double level_end = 0.0;  ///< the level the step goes to
  double start = 0.0;      ///< the comparison's start value at t0 (≥ σ̄(t0))
  Interval rest{0.0};      ///< equilibrium of the comparison ODE (beyond level_end)
  Interval rate{0.0};      ///< its rate c + K·(line slope) (> 0)
  bool rising = false;
};

/// An upper bound of a time, or why there is none.
struct TimeBound {
  bool covered = false;
  double time = 0.0;  ///< s (when covered)
  std::string reason;
};

struct SigmaBound {
  bool covered = false;
  std::string reason;  ///< when not covered; a note when the tail is not σ∞'s upper end
  SigmaInf sigma_inf;
  /// Consecutive steps from t = 0, all falling or all rising.
  std::vector<SigmaSegment> segments;
  double tail_start = 0.0;  ///< σ̄(t) ≤ tail_upper for every t ≥ tail_start
  double tail_upper = 0.0;  ///< σ∞'s upper end (or the next double above the comparison's rest), or the last level reached (see reason)

  /// An upper bound of σ̄(t), t ≥ 0 (tight within the steps); +∞ when not covered.
  double upper(double t) const;
  /// The piecewise-constant bound: the start value of t's step, tail_upper after.
  double step_upper(double t) const;
  /// An upper bound of the first time σ̄ ≤ level; not covered for a level
  /// below tail_upper (σ̄ need not reach it in finite time).
  TimeBound time_to_reach(double level) const;
  std::string brief_report() const;
};

/// The rigorous bound of σ̄ (SPEC §13 item 1). While σ̄ decreases (σ0 above
/// σ∞'s upper end), step k goes from level u_k to a_{k+1} < u_k: ψ is bounded
/// below on [a, u] by a line L (sat: ψ itself, linear on either side of Φ,
/// levels never straddle Φ; tanh: its chord, concave on σ ≥ 0, lowered until
/// interval evaluation certifies L ≤ tanh at both ends), so G(σ) = −cσ − K·L(σ)
/// + D ≥ F on [a, u] and the solution y of y' = G(y), y(t_k) = u_k bounds σ̄
/// while y ∈ [a, u]; y reaches a at t_k + τ, τ = ln((u − rest)/(a − rest))/rate,
/// rounded up. When σ0 ≤ σ∞'s upper end, σ̄ rises: the same comparison in
/// steps upwards (see rising_steps in the .cpp), then σ∞'s upper end.
SigmaBound sigma_bound(const SigmaBoundOptions& options);

}  // namespace qcd::verify::proof
