#include "verify/proof/sigma_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace qcd::verify::proof {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(const Interval& x) { return std::isfinite(x.lower()) && std::isfinite(x.upper()); }

// The constants at one corner, as point intervals.
struct Corner {
  Interval c, K, phi, D;
};

// h(σ) = c·σ + K·ψ(σ/Φ) − D, increasing in σ.
Interval root_function(Switching sw, const Corner& k, double sigma) {
  const Interval x(sigma);
  const Interval v = x / k.phi;
  const Interval psi = sw == Switching::tanh ? tanh(v) : boost::numeric::min(v, Interval(1.0));
  return k.c * x + k.K * psi - k.D;
}

// σ∞ at one corner (point constants; sigma ≥ 0 throughout).
Interval corner_sigma_inf(Switching sw, const Corner& k) {
  if (sw == Switching::sat) {
    // Inside the layer c σ + K σ/Φ = D; outside c σ + K = D (SPEC §13 item 1).
    const Interval inside = k.D / (k.c + k.K / k.phi);
    if (inside.upper() <= k.phi.lower()) return inside;
    const Interval outside = (k.D - k.K) / k.c;
    if (inside.lower() > k.phi.upper()) return outside;
    return boost::numeric::hull(inside, outside);  // at Φ both equal Φ: one of them is the root
  }
  // tanh: bisection with certified signs; h(0) = −D ≤ 0 exactly, h(D/c) ≥ c·(D/c) − D ≥ 0.
  double lo = 0.0, hi = (k.D / k.c).upper();
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    const Interval v = root_function(sw, k, mid);
    if (v.upper() <= 0.0) {
      lo = mid;
    } else if (v.lower() >= 0.0) {
      hi = mid;
    } else {
      // The root is within rounding of mid: shrink each side towards it.
      double a = lo, b = mid;
      for (int j = 0; j < 200 && b > a && 0.5 * (a + b) > a && 0.5 * (a + b) < b; ++j) {
        const double m = 0.5 * (a + b);
        (root_function(sw, k, m).upper() <= 0.0 ? a : b) = m;
      }
      lo = a;
      a = mid;
      b = hi;
      for (int j = 0; j < 200 && b > a && 0.5 * (a + b) > a && 0.5 * (a + b) < b; ++j) {
        const double m = 0.5 * (a + b);
        (root_function(sw, k, m).lower() >= 0.0 ? b : a) = m;
      }
      hi = b;
      break;
    }
  }
  return Interval(lo, hi);
}

Corner upper_corner(const SigmaEquation& eq) {
  return {Interval(eq.c.lower()), Interval(eq.K.lower()), Interval(eq.boundary_layer.upper()),
          Interval(eq.drive.upper())};
}
Corner lower_corner(const SigmaEquation& eq) {
  return {Interval(eq.c.upper()), Interval(eq.K.upper()), Interval(eq.boundary_layer.lower()),
          Interval(std::max(0.0, eq.drive.lower()))};
}

// A line L(σ) = slope·σ + intercept with L ≤ ψ(σ/Φ) on [a, u] ⊂ [0, ∞).
struct Chord {
  Interval slope, intercept;
};

Chord lower_chord(Switching sw, const Interval& phi, double a, double u) {
  if (sw == Switching::sat) {
    // Levels never straddle Φ: ψ is 1 above it, σ/Φ below it (exactly).
    if (a >= phi.upper()) return {Interval(0.0), Interval(1.0)};
    return {Interval(1.0) / phi, Interval(0.0)};
  }
  // tanh is concave on σ ≥ 0: a line below it at both ends is below it on [a, u].
  const double ta = tanh(Interval(a) / phi).lower(), tu = tanh(Interval(u) / phi).lower();
  const double slope = std::max(0.0, (tu - ta) / (u - a));
  double intercept = ta - slope * a;
  for (int it = 0; it < 8; ++it) {
    const double excess = std::max((Interval(slope) * Interval(a) + Interval(intercept)).upper() - ta,
                                   (Interval(slope) * Interval(u) + Interval(intercept)).upper() - tu);
    if (excess <= 0.0) break;
    intercept = (Interval(intercept) - Interval(excess)).lower();
  }
  return {Interval(slope), Interval(intercept)};
}

// The comparison solution y(τ) = rest + (u − rest)·e^{−rate·τ} (u > rest):
// increasing in rest, decreasing in rate and τ. Its time to fall from u to
// level, τ = ln((u − rest)/(level − rest))/rate, grows with rest and falls with
// rate. Both are evaluated at the ends that make them large, as points, so
// that the interval of rest does not enter twice (near σ∞, level − rest is
// tiny and a double use of rest's width would compound over the steps).
Interval step_time(double u, double level, const Interval& rest, const Interval& rate) {
  const Interval r(rest.upper());
  return log((Interval(u) - r) / (Interval(level) - r)) / Interval(rate.lower());
}
double comparison_upper(double u, const Interval& rest, const Interval& rate, double tau) {
  const Interval r(rest.upper());
  return (r + (Interval(u) - r) * exp(-Interval(rate.lower()) * Interval(tau))).upper();
}

}  // namespace

bool SigmaEquation::is_valid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (switching == Switching::sign)
    return fail("switching sign: outside SPEC §13 (no boundary layer; sup|ψ'| is unbounded)");
  if (!finite(c) || !finite(K) || !finite(boundary_layer) || !finite(drive))
    return fail("c, K, Φ and D must be finite");
  if (c.lower() <= 0.0) return fail("c = kd·β·λ ≤ 0: no finite σ∞ (SPEC §13 needs λ > 0)");
  if (K.lower() < 0.0) return fail("K = kd·β·k < 0");
  if (boundary_layer.lower() <= 0.0) return fail("Φ ≤ 0: no boundary layer");
  if (drive.lower() < 0.0) return fail("D = kd·d⁺ < 0");
  return true;
}

SigmaEquation sigma_equation(ControllerType type, const ChannelGains<double>& gains, Switching switching,
                             double boundary_layer, const Interval& beta, const Interval& d_plus) {
  const Interval kd(type == ControllerType::smc_bs ? 1.0 : gains.kd);
  SigmaEquation eq;
  eq.switching = switching;
  eq.c = kd * beta * Interval(gains.lambda);
  eq.K = kd * beta * Interval(gains.k);
  eq.boundary_layer = Interval(boundary_layer);
  eq.drive = kd * d_plus;
  return eq;
}

SigmaInf sigma_inf(const SigmaEquation& eq) {
  SigmaInf out;
  if (!eq.is_valid(&out.reason)) return out;
  const Interval hi = corner_sigma_inf(eq.switching, upper_corner(eq));
  const Interval lo = corner_sigma_inf(eq.switching, lower_corner(eq));
  out.value = Interval(std::min(lo.lower(), hi.lower()), std::max(lo.upper(), hi.upper()));
  out.covered = true;
  return out;
}

bool SigmaBoundOptions::is_valid(std::string* error) const {
  if (!equation.is_valid(error)) return false;
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!std::isfinite(sigma0) || sigma0 < 0.0) return fail("σ̄(0) must be finite and ≥ 0");
  if (!(level_ratio > 0.0 && level_ratio < 1.0)) return fail("level_ratio must lie in (0, 1)");
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1.0)) return fail("relative_tolerance must lie in (0, 1)");
  if (max_segments < 1) return fail("max_segments must be ≥ 1");
  return true;
}

namespace {

// σ̄ rising from σ0 < σ∞: step k goes up from u_k to a_{k+1} < σ∞'s lower
// end. The line L below ψ on [u, a] (as in the falling case) gives G ≥ F
// there, and y' = G(y), y(t_k) = u_k, rises towards its rest (> a) as
// y(τ) = rest − (rest − u)·e^{−rate·τ}, reaching a at
// τ = ln((rest − u)/(rest − a))/rate: σ̄ ≤ min(a, y) until then. The step ends
// at the lower end of that time (τ falls with rest and rate: both at their
// upper ends), so σ̄ ≤ a on the whole step. σ̄ < σ∞ ≤ σ∞'s upper end always,
// which is the tail from the last step on.
void rising_steps(const SigmaBoundOptions& options, const Corner& k, const Interval& root, SigmaBound* b) {
  const Switching sw = options.equation.switching;
  const double phi = k.phi.upper();
  // σ̄ < σ∞ stays below the tail's σ∞ upper end; stop where the steps are
  // within relative_tolerance/10 of σ∞ itself, so that the jump to the tail
  // is small against σ∞ (σ∞ > 0 here: σ0 ≥ 0 lies below it).
  const double r_lo = root.lower();
  double u = options.sigma0, t = 0.0;
  while (r_lo - u > 0.1 * options.relative_tolerance * r_lo && long(b->segments.size()) < options.max_segments) {
    double a = r_lo - (r_lo - u) * (1.0 - options.level_ratio);
    if (!(a > u)) break;
    if (sw == Switching::sat && u < phi && a > phi) a = phi;  // never straddle the layer's edge
    const Chord chord = lower_chord(sw, k.phi, u, a);
    const Interval rate = k.c + k.K * chord.slope;
    const Interval rest = (k.D - k.K * chord.intercept) / rate;
    if (!(rest.lower() > a) || !(rate.lower() > 0.0)) break;
    const Interval r(rest.upper()), rt(rate.upper());
    const double tau = (log((r - Interval(u)) / (r - Interval(a))) / rt).lower();
    const double t1 = (Interval(t) + Interval(tau)).lower();
    if (!(tau > 0.0) || !(t1 > t) || !std::isfinite(t1)) break;
    b->segments.push_back({t, t1, a, a, u, rest, rate, true});
    t = t1;
    u = a;
  }
  b->tail_start = t;
  b->tail_upper = root.upper();
}

}  // namespace

SigmaBound sigma_bound(const SigmaBoundOptions& options) {
  SigmaBound b;
  if (!options.is_valid(&b.reason)) return b;
  b.sigma_inf = sigma_inf(options.equation);
  const Corner k = upper_corner(options.equation);
  const Switching sw = options.equation.switching;
  // The bound follows the upper corner; its σ∞ is what σ̄ approaches.
  const Interval root = corner_sigma_inf(sw, k);
  const double s_hi = root.upper();
  b.covered = true;
  if (options.sigma0 <= s_hi) {
    rising_steps(options, k, root, &b);
    return b;
  }
  const double phi = k.phi.upper();
  const double scale = s_hi + phi;
  double u = options.sigma0, t = 0.0;
  while (true) {
    bool last = u - s_hi <= options.relative_tolerance * scale;
    double a = last ? s_hi : s_hi + (u - s_hi) * (1.0 - options.level_ratio);
    if (!(a < u) || a <= s_hi) {
      a = s_hi;
      last = true;
    }
    if (sw == Switching::sat && u > phi && a < phi) {  // never straddle the layer's edge
      a = phi;
      last = false;
    }
    Chord chord = lower_chord(sw, k.phi, a, u);
    Interval rate = k.c + k.K * chord.slope;
    Interval rest = (k.D - k.K * chord.intercept) / rate;
    if (last && !(rest.upper() < a)) {
      // The rest of the comparison encloses σ∞ to rounding (sat: exactly the
      // same formula): aim at the next double above it instead.
      const double above = std::nextafter(std::max(a, rest.upper()), kInf);
      if (above < u) {
        a = above;
        chord = lower_chord(sw, k.phi, a, u);
        rate = k.c + k.K * chord.slope;
        rest = (k.D - k.K * chord.intercept) / rate;
      }
    }
    if (!(rest.upper() < a) || !(rate.lower() > 0.0)) {
      // The comparison ODE cannot be shown to reach a: σ̄ ≤ u from t on (monotone).
      b.reason = "tail is the last level reached, not σ∞'s upper end (the comparison could not reach it)";
      break;
    }
    const Interval tau = step_time(u, a, rest, rate);
    const double t1 = (Interval(t) + tau).upper();
    if (!std::isfinite(t1)) {
      b.reason = "step time not finite: tail is the last level reached";
      break;
    }
    b.segments.push_back({t, t1, u, a, u, rest, rate, false});
    t = t1;
    u = a;
    if (last) break;
    if (long(b.segments.size()) >= options.max_segments) {
      b.reason = "max_segments reached: tail is the last level reached, not σ∞'s upper end";
      break;
    }
  }
  b.tail_start = t;
  b.tail_upper = u;
  return b;
}

double SigmaBound::upper(double t) const {
  if (!covered || !(t >= 0.0)) return kInf;
  if (t >= tail_start || segments.empty()) return tail_upper;
  auto it = std::upper_bound(segments.begin(), segments.end(), t,
                             [](double v, const SigmaSegment& s) { return v < s.t1; });
  if (it == segments.end()) return tail_upper;
  const SigmaSegment& s = *it;
  if (s.rising) {
    // y rises in τ, with rest and with rate: all at their upper ends.
    const Interval r(s.rest.upper());
    const double tau = (Interval(t) - Interval(s.t0)).upper();
    const Interval y = r - (r - Interval(s.start)) * exp(-Interval(s.rate.upper()) * Interval(tau));
    return std::min(s.level_end, y.upper());
  }
  // y decreases in τ: the lower end of τ = t − t0 gives an upper bound.
  const double tau = std::max(0.0, (Interval(t) - Interval(s.t0)).lower());
  return std::min(s.upper, std::max(s.level_end, comparison_upper(s.start, s.rest, s.rate, tau)));
}

double SigmaBound::step_upper(double t) const {
  if (!covered || !(t >= 0.0)) return kInf;
  if (t >= tail_start || segments.empty()) return tail_upper;
  auto it = std::upper_bound(segments.begin(), segments.end(), t,
                             [](double v, const SigmaSegment& s) { return v < s.t1; });
  return it == segments.end() ? tail_upper : it->upper;
}

TimeBound SigmaBound::time_to_reach(double level) const {
  TimeBound out;
  if (!covered) {
    out.reason = "σ bound not covered: " + reason;
    return out;
  }
  if (!std::isfinite(level)) {
    out.reason = "level not finite";
    return out;
  }
  const double start = segments.empty() || segments.front().rising ? tail_upper : segments.front().start;
  if (!segments.empty() && segments.front().rising && level >= segments.front().start) {
    out.covered = true;  // σ̄ starts at or below level
    out.time = 0.0;
    return out;
  }
  if (level >= start) {
    out.covered = true;
    out.time = 0.0;
    return out;
  }
  if (level < tail_upper) {
    out.reason = "level below the bound's final value (σ∞'s upper end or the last level): not reached in finite time";
    return out;
  }
  // The first step whose end level is ≤ level; on it y reaches level at
  // t0 + ln((u − rest)/(level − rest))/rate, and σ̄ ≤ y until then.
  for (const SigmaSegment& s : segments) {
    if (s.rising || s.level_end > level) continue;
    if (level == s.level_end) {
      out.time = s.t1;
    } else {
      const Interval tau = step_time(s.start, level, s.rest, s.rate);
      out.time = std::min(s.t1, (Interval(s.t0) + tau).upper());
    }
    out.covered = true;
    return out;
  }
  out.covered = true;
  out.time = tail_start;
  return out;
}

std::string SigmaBound::brief_report() const {
  std::ostringstream os;
  if (!covered) {
    os << "σ bound: not covered (" << reason << ")";
    return os.str();
  }
  os << "σ bound: σ∞ ∈ [" << sigma_inf.value.lower() << ", " << sigma_inf.value.upper() << "], "
     << segments.size() << " steps, σ̄ ≤ " << tail_upper << " from t = " << tail_start << " s";
  if (!reason.empty()) os << " (" << reason << ")";
  return os.str();
}

}  // namespace qcd::verify::proof
