#pragma once
/// SPEC §8's feasibility through the tilt limit: the x and y laws command
/// accelerations the attitude loop can only deliver up to
///   a_max = a_g,min · tan(max_tilt),
/// so their switching gains can only dominate d⁺_x, d⁺_y when
///   d⁺_x < a_max                 (necessary, for any gains), and
///   k_x·(1 + margin) ≥ d⁺_x with k_x ≤ a_max   (the switching term fits under the limit)
/// (likewise y). What "the rest of the x law over X" takes from a_max is not
/// bounded here (it needs the error and integral envelopes, which X does not
/// hold); the check is therefore the necessary part: a case that fails it
/// cannot be certified by any gains, a case that passes may still be limited
/// by the rest of the law.
///
/// a_g,min, the smallest a_g = max(a_z + g, 0.1 g) over the envelope, comes
/// from the inputs U that d⁺ assumes: the position loop sets
/// u_z = m̂·a_g / max(cφ cθ, 0.3), so over X × U
///   a_g ≥ max(0.1 g, u_z,min · max(cos φ̄ · cos θ̄, 0.3) / m̂),
/// φ̄, θ̄ the largest |φ|, |θ| of X. U is the case's input box (`bound.inputs`);
/// it is an assumption like X, for falsification to check.
///
/// The largest disturbance scale for which the necessary condition holds,
/// s_en*, is found by bisection on the rigorous upper bound of d⁺ over
/// s_en ∈ [0, s] (nondecreasing in s by construction: the box grows).
#include <cmath>
#include <limits>
#include <string>

#include "core/state.hpp"
#include "verify/bound.hpp"

namespace qcd::verify {

struct TiltFeasibilityOptions {
  /// P × X × U and the amplitudes, as d⁺ is taken over (P's parameter
  /// ranges set in the coordinates; s_en its range or value).
  BoundProblem envelope;
  double max_tilt = 35.0 * 3.14159265358979323846 / 180.0;  ///< rad, the controller's tilt limit
  double margin = 0.05;              ///< k(1 + margin) ≥ d⁺
  BoundOptions bound;                ///< for d⁺_x, d⁺_y
  bool find_s_en_limit = true;       ///< bisect for s_en* (a few more bounds)
  double s_en_tolerance = 1e-3;      ///< absolute, on s_en*
  double s_en_search_max = 10.0;     ///< upper end of the bisection when the case's s_en passes

  bool is_valid(std::string* error) const;
};

/// One translational axis.
struct TiltAxis {
  Channel channel = kChX;
  double dplus_lower = 0.0, dplus_upper = 0.0;  ///< d⁺ bracket over the envelope
  double k_min = 0.0;     ///< (1 + margin)·d⁺_upper: the least switching gain that dominates
  bool necessary = false;  ///< d⁺_upper < a_max (proved); false also when undecided
  bool violated = false;   ///< d⁺_lower ≥ a_max (a witness: no gains can hold)
  bool gain_room = false;  ///< k_min ≤ a_max: a switching gain fits under the limit
};

struct TiltFeasibility {
  std::string message;     ///< invalid options or a failed bound: why; empty otherwise
  double a_g_min = 0.0;    ///< m/s²
  double a_max = 0.0;      ///< m/s²
  TiltAxis x, y;
  /// Both axes: necessary condition proved and room for the gain.
  bool feasible() const { return x.necessary && y.necessary && x.gain_room && y.gain_room; }
  /// s_en*: the largest scale (within tolerance, below it) for which d⁺ < a_max
  /// is proved on both axes; NaN when not searched, 0 when it fails even at 0.
  double s_en_limit = std::numeric_limits<double>::quiet_NaN();
  int bounds_computed = 0;
  /// What binds, e.g. "d⁺_x = 9.1 > a_max = 6.9: no gains can hold at s_en = 0.5"; empty when feasible.
  std::string binding;
  bool is_valid() const { return message.empty(); }
};

/// a_g,min of the envelope (header comment).
double smallest_thrust_acceleration(const BoundProblem& envelope);

TiltFeasibility tilt_feasibility(const TiltFeasibilityOptions& options);

}  // namespace qcd::verify
