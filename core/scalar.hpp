#pragma once
/// Helpers that let one body of model code run on double, ceres::Jet and
/// interval scalars (STYLE: "branches on a Scalar value go through one small
/// helper that each scalar type can specialise").
#include <cmath>
#include <type_traits>

namespace qcd {

/// Operations whose meaning depends on the scalar type. The primary template
/// serves double and ceres::Jet (anything with a real part); verify/interval.hpp
/// specialises it for the interval type.
template <class T>
struct ScalarOps {
  /// The real value used for decisions (the Jet's real part).
  static double value(const T& x) {
    if constexpr (std::is_arithmetic_v<T>) {
      return static_cast<double>(x);
    } else {
      return ScalarOps<std::remove_cvref_t<decltype(x.a)>>::value(x.a);
    }
  }
  static T max(const T& a, const T& b) { return value(a) >= value(b) ? a : b; }
  static T min(const T& a, const T& b) { return value(a) <= value(b) ? a : b; }
  /// sqrt(max(x, 0)), with a zero derivative at and below 0 rather than NaN.
  static T sqrt_nonneg(const T& x) {
    using std::sqrt;
    return value(x) > 0.0 ? T(sqrt(x)) : T(0.0);
  }
};

/// A scalar that carries a value and derivative lanes (ceres::Jet: members a
/// and v): code that scales or accumulates one can work lane by lane instead
/// of through Jet × Jet products with constants.
template <class T>
concept JetLike = requires(const T& s) {
  s.a;
  s.v;
};

template <class T>
double value_of(const T& x) { return ScalarOps<T>::value(x); }
template <class T>
T smax(const T& a, const T& b) { return ScalarOps<T>::max(a, b); }
template <class T>
T smin(const T& a, const T& b) { return ScalarOps<T>::min(a, b); }
template <class T>
T clamp(const T& x, const T& lo, const T& hi) { return smin(smax(x, lo), hi); }
template <class T>
T sqrt_nonneg(const T& x) { return ScalarOps<T>::sqrt_nonneg(x); }

}  // namespace qcd
