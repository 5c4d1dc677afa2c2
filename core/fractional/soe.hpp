#pragma once
/// The fast fractional operator: the GL kernel of SPEC §6 written as a sum of
/// exponentials (each a one-pole recursion) plus exact weights for the most
/// recent steps.
///
/// For j > α the GL weights have the exact Laplace form (Beta integral with
/// x = e^(−s)):
///   w_j = −(sin πα / π) ∫_0^∞ e^(−s j) (e^s − 1)^α ds,        −1 < α < 2,
/// with no Gamma function of α anywhere, so weights and their α-derivatives
/// are closed-form and Jet-friendly. The integral is discretised on a node set
/// that depends only on the tolerance, the horizon and the interval α lies in
/// ((−1,0], (0,1], (1,2)), never on α itself, so the operator is smooth in α:
///  * s ∈ [0, s_a], s_a = 1/horizon: w^α-weighted interpolatory quadrature on
///    fixed Chebyshev points (weights from the closed-form Legendre moments
///    ∫_0^1 w^α P̃_k(w) dw = Π_{i<k}(α − i) / Π_{i≤k+1}(α + i));
///  * s ∈ [s_a, s_max]: composite Gauss–Legendre in u = ln s, panels ≤ 3 wide;
///  * the tail beyond s_max is below 5 % of the tolerance for j ≥ local window.
/// Steps j < local window use the exact GL weights.
///
/// Promise (checked by tests/core/test_fractional.cpp): for n0 ≤ j ≤ horizon
/// the history weights have relative error ≤ tol, hence
///   |y_soe,n − y_gl,n| ≤ tol · h^(−α) Σ_{j≥n0} |w_j| |f_{n−j}|.
/// Beyond `horizon` steps the bound lapses gradually (the smallest exponents
/// stop resolving the kernel).
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <vector>

#include <Eigen/Dense>

#include "core/fractional/gl.hpp"
#include "core/scalar.hpp"

namespace qcd {

/// The α-independent part of an SOE operator: exponents per step and the
/// quadrature data from which the α-dependent weights follow.
struct SoeDesign {
  int local = 16;                      ///< n0: steps with exact GL weights
  double small_scale = 0.0;            ///< s_a
  int small_count = 0;                 ///< nodes in [0, s_a] (first in `exponents`)
  std::vector<double> exponents;       ///< s_k per step (r_k = e^(−s_k))
  std::vector<double> log_factor;      ///< small: ln((e^s−1)/s); panels: ln(e^s − 1)
  std::vector<double> panel_weight;    ///< panels: Gauss–Legendre weight × s (du = ds/s)
  Eigen::MatrixXd small_inverse;       ///< L⁻¹, L(k,i) = P̃_k(w_i)
};

/// P_m(z) and its derivative P_m'(z) = m (z P_m − P_{m−1})/(z² − 1), by the
/// three-term recurrence (k P_k = (2k − 1) z P_{k−1} − (k − 1) P_{k−2}).
inline void legendre_with_derivative(int m, double z, double* p, double* dp) {
  double p0 = 1.0, p1 = z;
  for (int k = 2; k <= m; ++k) {
    const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  if (m == 1) p0 = 1.0;
  *p = p1;
  *dp = m * (z * p1 - p0) / (z * z - 1.0);
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the recurrence).
inline void gauss_legendre(int m, std::vector<double>* x, std::vector<double>* w) {
  x->assign(std::size_t(m), 0.0);
  w->assign(std::size_t(m), 0.0);
  for (int i = 0; i < m; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (m + 0.5));
    double p = 0.0, dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      legendre_with_derivative(m, z, &p, &dp);
      const double dz = p / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-15) break;
    }
    legendre_with_derivative(m, z, &p, &dp);
    (*x)[std::size_t(i)] = z;
    (*w)[std::size_t(i)] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

/// Shifted Legendre polynomials P̃_0 … P̃_{m−1} at w ∈ [0, 1].
inline void shifted_legendre(double w, int m, double* out) {
  const double z = 2.0 * w - 1.0;
  out[0] = 1.0;
  if (m > 1) out[1] = z;
  for (int k = 2; k < m; ++k) out[k] = ((2.0 * k - 1.0) * z * out[k - 1] - (k - 1.0) * out[k - 2]) / k;
}

/// Node set for orders in the class of `order` (−1 < order < 2), relative
/// weight tolerance `tol`, valid for j ≤ horizon. Node counts come from the
/// measured quadrature error per class (tests/core/test_fractional.cpp prints
/// it): Gauss–Legendre panels ≤ 3 wide in ln s with m nodes reach about
/// E·ρ^(−(m−9)), (E, ρ) = (1.1e-7, 6), (1.5e-6, 5.4), (7.8e-6, 5) for the
/// classes (−1,0], (0,1], (1,2); m is the smallest with that ≤ tol/2.
inline SoeDesign soe_design(double order, double tol, long horizon, int local = 16) {
  SoeDesign d;
  d.local = local;
  const int cls = order <= 0.0 ? 0 : (order <= 1.0 ? 1 : 2);
  const double worst_order = double(cls);  // class upper end: slowest tail
  // Small part: interpolation error of e^(−Xw) on m Chebyshev points, X ≤ 1.
  int ms = 3;
  for (double fact = 6.0; 2.0 * std::pow(0.25, ms) / fact > 0.2 * tol && ms < 24; ++ms) fact *= (ms + 1);
  // Panels.
  const double e9[3] = {1.1e-7, 1.5e-6, 7.8e-6}, rho[3] = {6.0, 5.4, 5.0};
  int mp = 3;
  while (e9[cls] * std::pow(rho[cls], -(mp - 9)) > 0.5 * tol && mp < 40) ++mp;
  // Upper cut: relative tail Γ(n0+1)/(Γ(n0−a)Γ(a+1)(n0−a)) e^(−s(n0−a)) ≤ 0.05 tol.
  const double a = worst_order, n0 = double(local);
  const double log_ratio =
      std::lgamma(n0 + 1.0) - std::lgamma(n0 - a) - std::lgamma(a + 1.0) - std::log(n0 - a);
  const double s_max = (log_ratio - std::log(0.05 * tol)) / (n0 - a);
  d.small_scale = 1.0 / double(horizon);

  d.small_count = ms;
  std::vector<double> wn(static_cast<std::size_t>(ms));
  Eigen::MatrixXd L(ms, ms);
  std::vector<double> p(static_cast<std::size_t>(ms));
  for (int i = 0; i < ms; ++i) {
    wn[std::size_t(i)] = 0.5 * (1.0 - std::cos(M_PI * (i + 0.5) / ms));
    shifted_legendre(wn[std::size_t(i)], ms, p.data());
    for (int k = 0; k < ms; ++k) L(k, i) = p[std::size_t(k)];
    const double s = d.small_scale * wn[std::size_t(i)];
    d.exponents.push_back(s);
    d.log_factor.push_back(std::log(std::expm1(s) / s));
    d.panel_weight.push_back(0.0);
  }
  d.small_inverse = L.inverse();

  const double ua = std::log(d.small_scale), ub = std::log(s_max);
  const int panels = std::max(1, int(std::ceil((ub - ua) / 3.0)));
  const double width = (ub - ua) / panels;
  std::vector<double> gx, gw;
  gauss_legendre(mp, &gx, &gw);
  for (int q = 0; q < panels; ++q) {
    for (int i = 0; i < mp; ++i) {
      const double u = ua + width * (q + 0.5 * (gx[std::size_t(i)] + 1.0));
      const double s = std::exp(u);
      d.exponents.push_back(s);
      d.log_factor.push_back(std::log(std::expm1(s)));
      d.panel_weight.push_back(0.5 * width * gw[std::size_t(i)] * s);
    }
  }
  return d;
}

namespace detail {
// The SOE recursion's two updates. For a Jet (members a and v) each is one
// pass over the value and the derivative lanes, in place: the arithmetic of
// `x = d * x + e` and `acc += w * s` with Ceres' operators, lane by lane in
// the same order (so the same bits), without their Jet temporaries.
template <class T>
void decay_add(T* x, double d, const T& e) {
  if constexpr (JetLike<T>) {
    x->a = x->a * d + e.a;
    x->v = x->v * d + e.v;
  } else {
    *x = d * *x + e;
  }
}
template <class T>
void add_product(T* acc, const T& w, const T& s) {
  if constexpr (JetLike<T>) {
    acc->v += w.a * s.v + w.v * s.a;
    acc->a += w.a * s.a;
  } else {
    *acc += w * s;
  }
}
}  // namespace detail

/// The SOE operator of order −1 < α < 2 (value of α fixes the class; α
/// itself may be a Jet). O(#exponentials + n0) per step, no allocation per step.
template <class T>
class SoeOperator {
 public:
  using Array = Eigen::Array<T, Eigen::Dynamic, 1>;

  SoeOperator(const T& order, double step, double tolerance, long horizon) {
    using std::exp;
    using std::pow;
    using std::sin;
    const SoeDesign d = soe_design(value_of(order), tolerance, horizon);
    local_ = d.local;
    const T scale = pow(T(step), -order);
    local_weights_ = gl_weights(order, std::size_t(local_));
    for (auto& w : local_weights_) w *= scale;
    ring_.assign(2 * std::size_t(local_), T(0.0));

    const int count = int(d.exponents.size());
    decay_.resize(count);
    weight_.resize(count);
    state_ = Array::Zero(count);
    exponents_ = d.exponents;
    // −(sin πα)/π h^(−α): the factor in front of the Laplace integral.
    const T front = -sin(T(M_PI) * order) / T(M_PI) * scale;
    // Small part: λ = L⁻¹ μ(α) with the closed-form Legendre moments.
    const int ms = d.small_count;
    std::vector<T> mu(static_cast<std::size_t>(ms));
    for (int k = 0; k < ms; ++k) {
      T num(1.0), den(1.0);
      for (int i = 0; i < k; ++i) num *= order - T(double(i));
      for (int i = 1; i <= k + 1; ++i) den *= order + T(double(i));
      mu[std::size_t(k)] = num / den;
    }
    const T small_front = exp((order + T(1.0)) * std::log(d.small_scale));
    for (int k = 0; k < count; ++k) {
      const double s = d.exponents[std::size_t(k)];
      decay_(k) = std::exp(-s);
      T c;
      if (k < ms) {
        T lambda(0.0);
        for (int i = 0; i < ms; ++i) lambda += d.small_inverse(k, i) * mu[std::size_t(i)];
        c = small_front * lambda * exp(order * d.log_factor[std::size_t(k)]);
      } else {
        c = T(d.panel_weight[std::size_t(k)]) * exp(order * d.log_factor[std::size_t(k)]);
      }
      // The state holds Σ_m r^m f_{n+1−n0−m}, i.e. lag j = n0 + m: fold r^n0 in.
      weight_(k) = front * c * T(std::exp(-s * local_));
    }
  }

  T gain() const { return local_weights_[0]; }
  const T& pending() const { return pending_; }
  void advance(const T& value) {
    head_ = head_ == 0 ? local_ - 1 : head_ - 1;
    ring_[std::size_t(head_)] = value;
    ring_[std::size_t(head_ + local_)] = value;
    ++count_;
    const T* f = ring_.data() + head_;  // f[0] = newest
    // The oldest sample of the window (lag n0 at the next step) enters the exponentials.
    // One term after the other, in index order, for every T: the decays are
    // fixed nodes, without derivative even when T is a Jet (a scalar product
    // per term instead of a Jet product), and the order is the one the
    // exported flight code (codegen/) repeats, so that it matches to rounding.
    const T& entering = f[local_ - 1];
    T acc(0.0);
    for (int k = 0; k < int(decay_.size()); ++k) {
      detail::decay_add(&state_(k), decay_(k), entering);  // state = decay·state + entering
      detail::add_product(&acc, weight_(k), state_(k));    // acc += weight·state
    }
    for (int j = 1; j < local_; ++j) detail::add_product(&acc, local_weights_[std::size_t(j)], f[j - 1]);
    pending_ = acc;
  }
  void reset() {
    std::fill(ring_.begin(), ring_.end(), T(0.0));
    state_.setZero();
    pending_ = T(0.0);
    head_ = 0;
    count_ = 0;
  }
  /// Exponentials plus the exact local window.
  int terms() const { return int(state_.size()) + local_; }
  int exponentials() const { return int(state_.size()); }
  int local_window() const { return local_; }
  /// The realisation's constants, for code generation (codegen/): the exact
  /// weights of lags 0 … n0−1 (h^(−α) included), and per exponential its
  /// decay e^(−s_k) and weight.
  const std::vector<T>& local_weights() const { return local_weights_; }
  const Eigen::ArrayXd& decays() const { return decay_; }
  const Array& exponential_weights() const { return weight_; }
  /// The operator's weight of lag j (h^(−α) ŵ_j), for checking the promise.
  double weight(long j) const {
    if (j < local_) return value_of(local_weights_[std::size_t(j)]);
    double acc = 0.0;
    for (int k = 0; k < int(state_.size()); ++k)
      acc += value_of(weight_(k)) * std::exp(-exponents_[std::size_t(k)] * double(j - local_));
    return acc;
  }

 private:
  int local_ = 16;
  std::vector<T> local_weights_, ring_;
  Eigen::ArrayXd decay_;  ///< e^(−s_k), one per exponential
  Array weight_, state_;
  std::vector<double> exponents_;
  T pending_ = T(0.0);
  int head_ = 0;
  long count_ = 0;
};

}  // namespace qcd
