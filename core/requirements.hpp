#pragma once
/// Requirements on a run (SPEC §11): signal temporal logic formulas over the
/// sampled signals of a trajectory, with their quantitative robustness
/// (Donzé and Maler's space semantics) and a smooth robustness for gradient
/// search.
///
///   predicate   signal-expression (<= | >= | < | >) signal-expression
///   temporal    always[a, b] φ   eventually[a, b] φ   (no interval: [0, inf))
///   logic       not φ   φ and ψ   φ or ψ   ( φ )
///   settle      settle(signal, tol, by) ≡ eventually[0, by] always[0, inf)
///               |signal − final(signal_ref)| <= tol·|final(signal_ref) − initial(signal)|
///
/// Signal expressions: numbers (an optional unit: `s`, `deg` (× π/180), `%`
/// (× 1/100)), signal names, + − * /, unary −, |·|, ( ). Robustness of
/// `e1 <= e2` at t is e2(t) − e1(t); `always` takes the minimum over its
/// window, `eventually` the maximum, `and` the minimum, `or` the maximum,
/// `not` the negation. A run satisfies a requirement iff its robustness at
/// t = 0 is > 0. Windows are clipped to the run: a window that lies beyond
/// the run's end is vacuous (always: +inf, eventually: −inf).
///
/// The smooth robustness replaces min and max by soft-min/soft-max with
/// temperature τ, −τ·log Σ e^{−x_i/τ} (pairwise, in a numerically stable
/// form), so it is differentiable in the signals and its Jets flow through;
/// it is within τ·log n of the exact value (n the number of values one
/// min/max combines, summed over the nesting) and equals it as τ → 0.
/// Reported robustness is always the exact one.
///
/// Both evaluations are O(samples) per operator (sliding windows by the
/// two-stack method, which needs only an associative combine).
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/scalar.hpp"

namespace qcd {

/// Where and why a formula's text cannot be read.
struct FormulaError {
  std::size_t column = 0;  ///< 1-based character position in the formula text
  std::string message;
};

/// The sampled signals of one run: times (strictly increasing) and one column
/// per name of the list the formula was parsed against.
template <class T>
struct SignalTable {
  std::vector<double> t;
  std::vector<std::vector<T>> columns;
};

class Requirement {
 public:
  /// Parses `text` against the signal names available (SPEC §11: any
  /// trajectory.csv column and the derived ones the caller provides).
  /// Returns false with the column and reason on an unknown signal, a
  /// malformed formula or an interval [a, b] with b < a or a < 0.
  static bool parse(std::string_view text, const std::vector<std::string>& signals, Requirement* out,
                    FormulaError* error);

  const std::string& text() const { return text_; }
  /// The longest time after t = 0 the formula looks at (inf for unbounded windows).
  double horizon() const;

  /// The exact robustness at t = 0.
  double robustness(const SignalTable<double>& signals) const;
  /// The smooth robustness at t = 0 with temperature tau > 0.
  template <class T>
  T smooth_robustness(const SignalTable<T>& signals, double tau) const;

  // The formula as a tree in one node pool (public for the evaluator; built by parse).
  enum class Op {
    constant, signal, initial, final, neg, abs, add, sub, mul, div,  // signal expressions
    predicate, negation, conjunction, disjunction, always, eventually  // formulas
  };
  struct Node {
    Op op = Op::constant;
    double value = 0.0;  ///< constant
    int signal = -1;     ///< signal, initial, final: column index
    int a = -1, b = -1;  ///< children (predicate: lhs − rhs is the robustness when `ge`)
    bool ge = true;      ///< predicate: lhs >= rhs (else lhs <= rhs)
    double lo = 0.0, hi = std::numeric_limits<double>::infinity();  ///< temporal window [lo, hi] (s)
  };
  const std::vector<Node>& nodes() const { return nodes_; }
  /// A signal expression of the tree as text ("|x - final(x_ref)|"), signals named from `names`.
  std::string expression_text(int node, const std::vector<std::string>& names) const;
  int root() const { return root_; }

 private:
  friend class FormulaParser;
  std::string text_;
  std::vector<Node> nodes_;
  int root_ = -1;
};

namespace detail {

/// min / max, or their smooth versions: softmin(a, b) = min − τ·log(1 + e^{−|a−b|/τ}).
template <class T>
struct Combine {
  bool smooth = false;
  double tau = 1.0;
  T lower(const T& x, const T& y) const {
    if (!smooth) return smin(x, y);
    using std::abs;
    using std::exp;
    using std::log;
    if (!std::isfinite(value_of(x))) return value_of(x) > 0 ? y : x;
    if (!std::isfinite(value_of(y))) return value_of(y) > 0 ? x : y;
    const T m = smin(x, y);
    return m - T(tau) * log(T(1.0) + exp(-abs(x - y) / T(tau)));
  }
  T upper(const T& x, const T& y) const { return -lower(-x, -y); }
};

/// out[k] = combine over j with t_j ∈ [t_k + lo, t_k + hi] of in[j]; `empty`
/// where that window holds no sample. The two-stack sliding-window method:
/// both window ends only move forward as k grows.
template <class T, class F>
std::vector<T> sliding_window(const std::vector<double>& t, const std::vector<T>& in, double lo, double hi, const F& f,
                              const T& empty) {
  const std::size_t n = t.size();
  std::vector<T> out(n, empty);
  // front stack: suffix aggregates of the older part; back: prefix aggregate of the newer part.
  std::vector<T> front_agg;
  std::vector<std::size_t> front_idx;
  std::vector<std::size_t> back_idx;
  T back_agg = empty;
  bool back_has = false;
  std::size_t next = 0;  // next sample to enter
  const double eps = 1e-9;
  for (std::size_t k = 0; k < n; ++k) {
    const double from = t[k] + lo - eps, to = t[k] + hi + eps;
    while (next < n && t[next] <= to) {
      if (t[next] >= from) {
        back_idx.push_back(next);
        back_agg = back_has ? f(back_agg, in[next]) : in[next];
        back_has = true;
      }
      ++next;
    }
    // drop samples before the window start
    auto drop_front = [&] {
      while (!front_idx.empty() && t[front_idx.back()] < from) {
        front_idx.pop_back();
        front_agg.pop_back();
      }
    };
    drop_front();
    if (front_idx.empty() && !back_idx.empty()) {
      // move the back stack over, building suffix aggregates
      for (std::size_t i = back_idx.size(); i-- > 0;) {
        const std::size_t j = back_idx[i];
        front_agg.push_back(front_agg.empty() ? in[j] : f(in[j], front_agg.back()));
        front_idx.push_back(j);
      }
      back_idx.clear();
      back_has = false;
      back_agg = empty;
      drop_front();
    }
    if (front_idx.empty() && !back_has) continue;
    if (front_idx.empty()) out[k] = back_agg;
    else if (!back_has) out[k] = front_agg.back();
    else out[k] = f(front_agg.back(), back_agg);
  }
  return out;
}

template <class T>
std::vector<T> evaluate_node(const Requirement& r, int id, const SignalTable<T>& s, const Combine<T>& c) {
  const Requirement::Node& nd = r.nodes()[std::size_t(id)];
  const std::size_t n = s.t.size();
  using Op = Requirement::Op;
  auto child = [&](int i) { return evaluate_node(r, i, s, c); };
  std::vector<T> out(n);
  switch (nd.op) {
    case Op::constant:
      std::fill(out.begin(), out.end(), T(nd.value));
      return out;
    case Op::signal:
      return s.columns[std::size_t(nd.signal)];
    case Op::initial:
      std::fill(out.begin(), out.end(), s.columns[std::size_t(nd.signal)].front());
      return out;
    case Op::final:
      std::fill(out.begin(), out.end(), s.columns[std::size_t(nd.signal)].back());
      return out;
    case Op::neg:
    case Op::negation: {
      out = child(nd.a);
      for (auto& v : out) v = -v;
      return out;
    }
    case Op::abs: {
      out = child(nd.a);
      for (auto& v : out) v = value_of(v) < 0.0 ? T(-v) : v;
      return out;
    }
    case Op::add:
    case Op::sub:
    case Op::mul:
    case Op::div:
    case Op::predicate: {
      const std::vector<T> x = child(nd.a), y = child(nd.b);
      for (std::size_t k = 0; k < n; ++k) {
        switch (nd.op) {
          case Op::add: out[k] = x[k] + y[k]; break;
          case Op::sub: out[k] = x[k] - y[k]; break;
          case Op::mul: out[k] = x[k] * y[k]; break;
          case Op::div: out[k] = x[k] / y[k]; break;
          default: out[k] = nd.ge ? T(x[k] - y[k]) : T(y[k] - x[k]); break;
        }
      }
      return out;
    }
    case Op::conjunction:
    case Op::disjunction: {
      const std::vector<T> x = child(nd.a), y = child(nd.b);
      for (std::size_t k = 0; k < n; ++k)
        out[k] = nd.op == Op::conjunction ? c.lower(x[k], y[k]) : c.upper(x[k], y[k]);
      return out;
    }
    case Op::always:
    case Op::eventually: {
      const std::vector<T> x = child(nd.a);
      const double inf = std::numeric_limits<double>::infinity();
      if (nd.op == Op::always)
        return sliding_window(s.t, x, nd.lo, nd.hi, [&](const T& p, const T& q) { return c.lower(p, q); }, T(inf));
      return sliding_window(s.t, x, nd.lo, nd.hi, [&](const T& p, const T& q) { return c.upper(p, q); }, T(-inf));
    }
  }
  return out;
}

}  // namespace detail

inline double Requirement::robustness(const SignalTable<double>& signals) const {
  detail::Combine<double> c;
  return detail::evaluate_node(*this, root_, signals, c).front();
}

template <class T>
T Requirement::smooth_robustness(const SignalTable<T>& signals, double tau) const {
  detail::Combine<T> c;
  c.smooth = true;
  c.tau = tau;
  return detail::evaluate_node(*this, root_, signals, c).front();
}

/// Both sides of one comparison of a requirement, evaluated on a run (for a
/// plot of a signal against its band): lhs ≥ rhs (ge) or lhs ≤ rhs.
struct PredicateSides {
  std::string lhs_text, rhs_text;
  bool ge = true;
  std::vector<double> lhs, rhs;
};
/// Every comparison of `r`, in the order of its node pool.
std::vector<PredicateSides> predicate_sides(const Requirement& r, const SignalTable<double>& s,
                                            const std::vector<std::string>& names);

}  // namespace qcd
