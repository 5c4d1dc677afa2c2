#pragma once
/// One interface for every realisation of the fractional operators of SPEC §6:
/// full-memory GL (reference), short-memory GL, Oustaloup and refined
/// Oustaloup filters, and the fast sum-of-exponentials operator (default).
///
/// Order α < 0: Riemann–Liouville integral of order −α; 0 < α < 2: GL/RL
/// derivative. Samples arrive at t_0 = 0, t_1 = h, …; step(f(t_n)) returns
/// the operator's value at t_n. T is double or ceres::Jet (the order itself
/// may be a Jet: every weight is a smooth closed form in α).
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "core/fractional/gl.hpp"
#include "core/fractional/oustaloup.hpp"
#include "core/fractional/soe.hpp"
#include "core/scalar.hpp"

namespace qcd {

enum class FractionalMethod { gl, gl_short, oustaloup, oustaloup_refined, soe };

/// Names: gl, gl_short, oustaloup, oustaloup_refined, soe. False for others.
bool parse_fractional_method(std::string_view name, FractionalMethod* out);
std::string_view to_string(FractionalMethod);
/// "gl, gl_short, oustaloup, oustaloup_refined, soe" (for error messages).
std::string_view fractional_method_names();

struct FractionalOptions {
  FractionalMethod method = FractionalMethod::soe;
  double tolerance = 1e-6;     ///< soe: promised accuracy vs full GL (relative weight error, see soe.hpp)
  int window = 1000;           ///< gl_short: memory length L in steps
  double omega_b = 1e-3, omega_h = 1e3;  ///< Oustaloup band (rad/s)
  int oustaloup_order = 5;     ///< Oustaloup N (2N+1 zero–pole pairs)
  bool tustin = false;         ///< Oustaloup discretisation: false = ZOH via the (diagonal) matrix exponential, true = Tustin
  bool first_order_hold = false;  ///< with tustin = false: hold the input linear between samples (no ZOH half-step lag)
  long horizon = 1000000;      ///< soe: number of steps T/h over which the tolerance holds
  bool is_valid(std::string* error) const;
};

/// Whether `method` realises order α: gl and gl_short any real α;
/// soe and both Oustaloup filters −1 < α < 2. False with *error set otherwise.
bool fractional_order_supported(FractionalMethod method, double order, std::string* error);

namespace detail {
struct MethodName {
  FractionalMethod method;
  std::string_view name;
};
inline constexpr MethodName kMethodNames[] = {{FractionalMethod::gl, "gl"},
                                       {FractionalMethod::gl_short, "gl_short"},
                                       {FractionalMethod::oustaloup, "oustaloup"},
                                       {FractionalMethod::oustaloup_refined, "oustaloup_refined"},
                                       {FractionalMethod::soe, "soe"}};
}  // namespace detail

inline bool parse_fractional_method(std::string_view name, FractionalMethod* out) {
  for (const auto& m : detail::kMethodNames)
    if (m.name == name) {
      if (out) *out = m.method;
      return true;
    }
  return false;
}

inline std::string_view to_string(FractionalMethod method) {
  for (const auto& m : detail::kMethodNames)
    if (m.method == method) return m.name;
  return "unknown";
}

inline std::string_view fractional_method_names() { return "gl, gl_short, oustaloup, oustaloup_refined, soe"; }

inline bool FractionalOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(tolerance >= 1e-13 && tolerance <= 1e-1))
    return fail("tolerance: expected a number from 1e-13 to 0.1, found " + std::to_string(tolerance));
  if (window < 1 || window > 100000000) return fail("window: expected an integer from 1 to 1e8, found " + std::to_string(window));
  if (!(omega_b > 0.0 && omega_h > omega_b && std::isfinite(omega_h)))
    return fail("Oustaloup band: expected 0 < omega_b < omega_h, found [" + std::to_string(omega_b) + ", " +
                std::to_string(omega_h) + "]");
  if (oustaloup_order < 1 || oustaloup_order > 30)
    return fail("oustaloup_order: expected an integer from 1 to 30, found " + std::to_string(oustaloup_order));
  if (horizon < 16 || horizon > 1000000000L)
    return fail("horizon: expected a step count from 16 to 1e9, found " + std::to_string(horizon));
  return true;
}

inline bool fractional_order_supported(FractionalMethod method, double order, std::string* error) {
  if (!std::isfinite(order)) {
    if (error) *error = "fractional order: expected a finite number";
    return false;
  }
  if (method == FractionalMethod::gl || method == FractionalMethod::gl_short) return true;
  if (order > -1.0 && order < 2.0) return true;
  if (error)
    *error = "fractional order: method " + std::string(to_string(method)) + " realises orders in (-1, 2), found " +
             std::to_string(order);
  return false;
}

template <class T>
class FractionalOperator {
 public:
  /// Throws std::invalid_argument for invalid options or an unsupported order.
  FractionalOperator(const T& order, double step, const FractionalOptions& options)
      : order_(order), impl_(make(order, step, options)) {}

  /// The operator's value at the current sample; advances the memory.
  T step(const T& value) {
    return std::visit(
        [&](auto& op) {
          const T out = op.gain() * value + op.pending();
          op.advance(value);
          return out;
        },
        impl_);
  }
  /// What step(value) would return, without advancing (for implicit schemes).
  T preview(const T& value) const {
    return std::visit([&](const auto& op) { return T(op.gain() * value + op.pending()); }, impl_);
  }
  /// The weight of the current sample in the output (step(v) = gain·v + preview(0)).
  T current_gain() const {
    return std::visit([](const auto& op) { return T(op.gain()); }, impl_);
  }
  void reset() {
    std::visit([](auto& op) { op.reset(); }, impl_);
  }
  /// Memory terms in use: GL n; gl_short min(n, L); soe exponentials + local
  /// window; Oustaloup the filter's modes.
  int terms() const {
    return std::visit([](const auto& op) { return op.terms(); }, impl_);
  }
  const T& order() const { return order_; }

  /// The SOE realisation, or nullptr for other methods (tests, reports).
  const SoeOperator<T>* soe() const { return std::get_if<SoeOperator<T>>(&impl_); }
  /// The Oustaloup realisation, or nullptr.
  const OustaloupFilter<T>* oustaloup() const { return std::get_if<OustaloupFilter<T>>(&impl_); }

 private:
  using Impl = std::variant<GlFullMemory<T>, GlShortMemory<T>, OustaloupFilter<T>, SoeOperator<T>>;
  static Impl make(const T& order, double step, const FractionalOptions& o) {
    std::string error;
    if (!o.is_valid(&error)) throw std::invalid_argument(error);
    if (!(step > 0.0) || !std::isfinite(step)) throw std::invalid_argument("fractional operator: step must be positive");
    if (!fractional_order_supported(o.method, value_of(order), &error)) throw std::invalid_argument(error);
    switch (o.method) {
      case FractionalMethod::gl: return GlFullMemory<T>(order, step);
      case FractionalMethod::gl_short: return GlShortMemory<T>(order, step, o.window);
      case FractionalMethod::oustaloup:
      case FractionalMethod::oustaloup_refined:
        return OustaloupFilter<T>(order, step, o.omega_b, o.omega_h, o.oustaloup_order,
                                  o.method == FractionalMethod::oustaloup_refined,
                                  o.tustin ? Discretisation::tustin
                                           : (o.first_order_hold ? Discretisation::first_order_hold : Discretisation::zoh));
      case FractionalMethod::soe: return SoeOperator<T>(order, step, o.tolerance, o.horizon);
    }
    throw std::invalid_argument("fractional operator: unknown method");
  }

  T order_;
  Impl impl_;
};

/// An operator's value and the time derivative of that value:
/// rate = d/dt (operator of order α) f = operator of order α+1 applied to the
/// same samples.
///
/// GL (full or short memory) and SOE: the rate is the backward difference of
/// the value, (y_n − y_(n−1))/h with y_(−1) = 0. For GL this is exact: the
/// order-(α+1) weights are the backward difference of the order-α ones,
/// w^(α+1)_j = w^α_j − w^α_(j−1). For SOE it is the same Laplace quadrature
/// applied to the order-(α+1) integrand, since
/// w^α_j − w^α_(j−1) = (sin πα/π) ∫ e^(−sj) (e^s − 1)^(α+1) ds: the local
/// window stays exact GL and the history weights become c_k e^(−s_k j)(1 − e^(s_k)),
/// smooth in j, so the difference does not amplify the quadrature error
/// (tests/core/test_fractional.cpp measures it against full GL of order α+1).
/// One memory instead of two halves the cost of every PFOID channel.
/// Oustaloup: a differenced filter output is not the order-(α+1) filter, so a
/// second filter of order α+1 is run on the same samples.
template <class T>
struct ValueAndRate {
  T value, rate;
};

template <class T>
class FractionalOperatorWithRate {
 public:
  FractionalOperatorWithRate(const T& order, double step, const FractionalOptions& options)
      : value_(order, step, options), inverse_step_(1.0 / step) {
    if (options.method == FractionalMethod::oustaloup || options.method == FractionalMethod::oustaloup_refined)
      rate_.emplace(T(order + T(1.0)), step, options);
  }
  ValueAndRate<T> step(const T& sample) {
    const T value = value_.step(sample);
    if (rate_) return {value, rate_->step(sample)};
    const T rate = (value - previous_) * inverse_step_;
    previous_ = value;
    return {value, rate};
  }
  void reset() {
    value_.reset();
    if (rate_) rate_->reset();
    previous_ = T(0.0);
  }
  int terms() const { return value_.terms() + (rate_ ? rate_->terms() : 0); }
  /// Whether the rate comes from a second operator of order α+1 (Oustaloup)
  /// rather than the backward difference of the value.
  bool separate_rate_operator() const { return rate_.has_value(); }

 private:
  FractionalOperator<T> value_;
  std::optional<FractionalOperator<T>> rate_;
  double inverse_step_;
  T previous_ = T(0.0);
};

/// I^a e and D^(1−a) e = d/dt I^a e (SPEC §5), fed with e: order −a and 1−a.
template <class T>
FractionalOperatorWithRate<T> make_integral_with_rate(const T& a, double step, const FractionalOptions& options) {
  return FractionalOperatorWithRate<T>(T(-a), step, options);
}

/// D^b e = I^(1−b) ė (Caputo, SPEC §5) and D^(1+b) e = d/dt D^b e, fed with
/// ė samples (the velocity error): orders b−1 and b on ė.
template <class T>
FractionalOperatorWithRate<T> make_caputo_with_rate(const T& b, double step, const FractionalOptions& options) {
  return FractionalOperatorWithRate<T>(T(b - T(1.0)), step, options);
}

/// How a Caputo derivative is fed.
enum class CaputoInput {
  derivative,  ///< samples of f′ (orders b ≤ 1)
  value,       ///< samples of f
};

/// Caputo derivative of order b (SPEC §5). Fed with f′ (CaputoInput::derivative,
/// 0 < b ≤ 1): D^b f = I^(1−b) f′, the operator of order b−1 on f′. Fed with f
/// (CaputoInput::value, 0 < b < 2): the RL/GL operator of order b applied to
/// f − f(0) (0 < b ≤ 1) or to f − f(0) − t (f(h) − f(0))/h (1 < b < 2, f′(0)
/// estimated by the first difference, an O(h) term like GL's own error).
/// For b ≤ 0 both forms are the RL integral of f.
template <class T>
class CaputoDerivative {
 public:
  CaputoDerivative(const T& order, double step, const FractionalOptions& options, CaputoInput input)
      : input_(input),
        second_order_(value_of(order) > 1.0),
        integral_(value_of(order) <= 0.0),
        op_(input == CaputoInput::derivative && value_of(order) > 0.0 ? T(order - T(1.0)) : order, step, options) {
    if (input == CaputoInput::derivative && value_of(order) > 1.0)
      throw std::invalid_argument("Caputo derivative fed with f': order must be at most 1");
  }
  T step(const T& sample) {
    if (input_ == CaputoInput::derivative || integral_) return op_.step(sample);
    if (n_ == 0) first_ = sample;
    if (n_ == 1) slope_ = sample - first_;
    T g = sample - first_;
    if (second_order_) g -= T(double(n_)) * slope_;
    ++n_;
    return op_.step(g);
  }
  void reset() {
    op_.reset();
    n_ = 0;
    first_ = slope_ = T(0.0);
  }
  int terms() const { return op_.terms(); }

 private:
  CaputoInput input_;
  bool second_order_, integral_;
  FractionalOperator<T> op_;
  long n_ = 0;
  T first_ = T(0.0), slope_ = T(0.0);
};

}  // namespace qcd
