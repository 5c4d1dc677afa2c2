#pragma once
/// Position loop of SPEC §5: desired accelerations → attitude references and
/// thrust.
#include <cmath>

#include "core/scalar.hpp"

namespace qcd {

template <class T>
struct AttitudeCommand {
  T phi_d, theta_d;           ///< rad, after the tilt limit
  T uz;                       ///< total thrust (N)
  bool tilt_limited = false;  ///< the tilt limit clipped φd or θd
  /// Smooth mode: the fraction of their input the x and y integrators take
  /// (1 well inside the limit, ½ at it, → 0 beyond); 1 otherwise.
  T gate = T(1);
  /// Guards of the singular configurations (SPEC §5), named so that callers
  /// can report them: az + g fell below the thrust floor (a fraction of g,
  /// ControllerConfig::thrust_floor, 0.1 by default), so a_g (and uz) sit at
  /// the floor instead of going to zero or negative;
  bool thrust_floor = false;
  /// cφ cθ fell below 0.3 (|θ| or |φ| near π/2), so uz uses 0.3 instead of
  /// dividing by a cosine going to zero.
  bool tilt_compensation_capped = false;
};

/// With a_g = max(az + g, floor·g) (floor = ControllerConfig::thrust_floor, 0.1): φd = asin(m(ax sψ − ay cψ)/T),
/// T = m·sqrt(ax² + ay² + a_g²), θd = atan2(ax cψ + ay sψ, a_g), each clipped
/// to ±max_tilt; the thrust uses the actual attitude, uz = m a_g / max(cφ cθ, 0.3).
/// `mass`, `g` are the controller's nominal values; ψ, φ, θ the measured attitude.
///
/// `smooth` (design runs, ControllerConfig::smooth_limits): instead of the
/// clip, the smooth saturation x/(1 + (x/L)⁸)^(1/8) (within 0.05 % of x for
/// |x| ≤ L/2, 0.917 L at x = L, → L), and `gate` = Π 1/(1 + (x/L)¹⁶) over
/// x = φd, θd before the limit, the smooth counterpart of the conditional
/// anti-windup's switch.
template <class T>
AttitudeCommand<T> position_loop(const T& ax, const T& ay, const T& az, const T& psi, const T& phi, const T& theta,
                                 const T& mass, const T& g, double max_tilt, bool smooth = false,
                                 double thrust_floor = 0.1) {
  using std::asin;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T a_g = smax(T(az + g), T(thrust_floor * g));
  const T tilt_cos = cos(phi) * cos(theta);
  const T cpsi = cos(psi), spsi = sin(psi);
  const T norm = sqrt(ax * ax + ay * ay + a_g * a_g);  // T / m
  T phi_d = asin((ax * spsi - ay * cpsi) / norm);
  T theta_d = atan2(ax * cpsi + ay * spsi, a_g);
  AttitudeCommand<T> out;
  const T lim(max_tilt);
  if (std::abs(value_of(phi_d)) > max_tilt || std::abs(value_of(theta_d)) > max_tilt) out.tilt_limited = true;
  if (smooth) {
    const auto limit = [&](const T& x, T* gate) {
      const T q = (x / lim) * (x / lim);
      const T q4 = (q * q) * (q * q);
      *gate = *gate / (T(1.0) + q4 * q4);
      return T(x / sqrt(sqrt(sqrt(T(1.0) + q4))));
    };
    out.phi_d = limit(phi_d, &out.gate);
    out.theta_d = limit(theta_d, &out.gate);
  } else {
    out.phi_d = clamp(phi_d, T(-lim), lim);
    out.theta_d = clamp(theta_d, T(-lim), lim);
  }
  out.thrust_floor = value_of(az + g) < thrust_floor * value_of(g);
  out.tilt_compensation_capped = value_of(tilt_cos) < 0.3;
  out.uz = mass * a_g / smax(tilt_cos, T(0.3));
  return out;
}

}  // namespace qcd
