#pragma once
/// Disturbance formulas of SPEC §3, templated on the scalar so that the
/// simulator (double), design (Jet) and the worst-case bounds (intervals) use
/// the same expressions. Vectors are ordered by channel [φ, θ, ψ, z, x, y]
/// and are accelerations added to the channel's second derivative.
#include <cmath>
#include <numbers>

#include "core/scalar.hpp"
#include "core/state.hpp"

namespace qcd {

/// External disturbance (SPEC §3): dφ = dθ = 7 + 2cos(2πt/3), dψ = 5 + 2cos(πt/2),
/// dx = dy = 18 + 4cos(πt/6), dz = −(18 + 4cos(πt/6)), all times `scale` (s_en).
/// `phase` φ (rad) shifts the three cosines together: they are harmonics of
/// ϑ = πt/6 (cos 4ϑ, cos 3ϑ, cos ϑ), and ϑ becomes πt/6 + φ — the same
/// disturbance started 6φ/π seconds later in its 12-s period.
template <class T>
Vec6<T> external_disturbance(const T& t, double scale, const T& phase = T(0.0)) {
  using std::cos;
  const double pi = std::numbers::pi;
  const T rot = T(7.0) + T(2.0) * cos(T(2.0 * pi / 3.0) * t + T(4.0) * phase);
  const T yaw = T(5.0) + T(2.0) * cos(T(pi / 2.0) * t + T(3.0) * phase);
  const T trans = T(18.0) + T(4.0) * cos(T(pi / 6.0) * t + phase);
  Vec6<T> d;
  d << rot, rot, yaw, -trans, trans, trans;
  return d * T(scale);
}

/// Aerodynamic disturbance (SPEC §3): A_ae·sin(2t + φ) on every channel
/// (the seed's φ = 0).
template <class T>
Vec6<T> aerodynamic_disturbance(const T& t, double amplitude, const T& phase = T(0.0)) {
  using std::sin;
  return Vec6<T>::Constant(T(amplitude) * sin(T(2.0) * t + phase));
}

/// Wind speed of a 1−cos discrete gust (MIL-F-8785C shape) that starts at
/// `start` (s), rises over `ramp` (s) and then holds `peak` (m/s).
template <class T>
T gust_speed(const T& t, double peak, double start, double ramp) {
  using std::cos;
  const double tv = value_of(t);
  if (tv <= start) return T(0.0);
  if (tv >= start + ramp) return T(peak);
  return T(0.5 * peak) * (T(1.0) - cos(T(std::numbers::pi / ramp) * (t - T(start))));
}

}  // namespace qcd
