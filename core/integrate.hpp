#pragma once
/// Fixed-step classical Runge–Kutta (SPEC §2 "Integration").
#include "core/scalar.hpp"

namespace qcd {

/// One RK4 step of dx/dt = f(t, x) from (t, x) with step h (s). Works for any
/// Eigen vector type; inputs are held constant by the caller's f (zero-order hold).
/// A constant of the scheme as the scalar multiplies it: for a Jet (a value
/// and derivatives, members a and v) a plain number, which scales the
/// derivatives lane by lane instead of multiplying by a Jet whose derivatives
/// are zero (the same values, without half the arithmetic).
template <class S>
auto rk4_constant(double c) {
  if constexpr (JetLike<S>)
    return c;
  else
    return S(c);
}

template <class Vector, class Derivative>
Vector rk4_step(const Derivative& f, double t, const Vector& x, double h) {
  using S = typename Vector::Scalar;
  const auto half_h = rk4_constant<S>(0.5 * h), full_h = rk4_constant<S>(h), sixth_h = rk4_constant<S>(h / 6.0),
             two = rk4_constant<S>(2.0);
  const Vector k1 = f(t, x);
  const Vector k2 = f(t + 0.5 * h, Vector(x + half_h * k1));
  const Vector k3 = f(t + 0.5 * h, Vector(x + half_h * k2));
  const Vector k4 = f(t + h, Vector(x + full_h * k3));
  return x + sixth_h * (k1 + two * k2 + two * k3 + k4);
}

}  // namespace qcd
