#pragma once
/// The seed's 12-state Euler-angle model (SPEC §2), z up.
#include <cmath>

#include "core/params.hpp"

namespace qcd {

/// The drift f of each rotational channel (ξ̈ = f + β·u + d), SPEC §5.
template <class P, class T>
Vec3<T> rotational_drift(const QuadParamsTpl<P>& p, const Vec12<T>& x, const T& omega_bar) {
  Vec3<T> f;
  f(0) = ((p.Jyy - p.Jzz) / p.Jxx) * x(kThetaDot) * x(kPsiDot) + (p.Jr / p.Jxx) * x(kThetaDot) * omega_bar;
  f(1) = ((p.Jzz - p.Jxx) / p.Jyy) * x(kPhiDot) * x(kPsiDot) - (p.Jr / p.Jyy) * x(kPhiDot) * omega_bar;
  f(2) = ((p.Jxx - p.Jyy) / p.Jzz) * x(kPhiDot) * x(kThetaDot);
  return f;
}

/// Time derivative of the 12-state vector [φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ]
/// for inputs u = [uz, uφ, uθ, uψ], net rotor speed Ω̄ (rad/s) and the lumped
/// disturbance accelerations d = [dφ, dθ, dψ, dz, dx, dy] (SPEC §2, §3).
template <class P, class T>
Vec12<T> euler_derivative(const QuadParamsTpl<P>& p, const Vec12<T>& x, const Vec4<T>& u,
                          const T& omega_bar, const Vec6<T>& d) {
  using std::cos;
  using std::sin;
  const T cphi = cos(x(kPhi)), sphi = sin(x(kPhi));
  const T cth = cos(x(kTheta)), sth = sin(x(kTheta));
  const T cpsi = cos(x(kPsi)), spsi = sin(x(kPsi));
  const T thrust_per_mass = u(kUz) / p.m;

  const Vec3<T> f = rotational_drift(p, x, omega_bar);
  Vec12<T> dx;
  dx(kPhi) = x(kPhiDot);
  dx(kPhiDot) = f(0) + (p.l / p.Jxx) * u(kUPhi) + d(kChPhi);
  dx(kTheta) = x(kThetaDot);
  dx(kThetaDot) = f(1) + (p.l / p.Jyy) * u(kUTheta) + d(kChTheta);
  dx(kPsi) = x(kPsiDot);
  dx(kPsiDot) = f(2) + u(kUPsi) / p.Jzz + d(kChPsi);
  dx(kZ) = x(kZDot);
  dx(kZDot) = cphi * cth * thrust_per_mass - p.g + d(kChZ);
  dx(kX) = x(kXDot);
  dx(kXDot) = (cphi * sth * cpsi + sphi * spsi) * thrust_per_mass + d(kChX);
  dx(kY) = x(kYDot);
  dx(kYDot) = (cphi * sth * spsi - sphi * cpsi) * thrust_per_mass + d(kChY);
  return dx;
}

/// Input gains β of the channels (SPEC §2): l/Jxx, l/Jyy, 1/Jzz, and 1 for
/// the translational channels, which are driven through desired accelerations.
template <class T>
Vec6<T> channel_input_gains(const QuadParamsTpl<T>& p) {
  Vec6<T> b;
  b << p.l / p.Jxx, p.l / p.Jyy, T(1) / p.Jzz, T(1), T(1), T(1);
  return b;
}

}  // namespace qcd
