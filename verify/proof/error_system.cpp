#include "verify/proof/error_system.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace qcd::verify::proof {
namespace {

using boost::numeric::abs;

bool exactly_zero(const Interval& x) { return x.lower() == 0.0 && x.upper() == 0.0; }

// +1 / −1 when the sign is certified, 0 otherwise.
int certified_sign(const Interval& x) { return x.lower() > 0.0 ? 1 : (x.upper() < 0.0 ? -1 : 0); }

Interval pi_interval() { return boost::numeric::interval_lib::pi<Interval>(); }

}  // namespace

Interval ModalKernel::value(const Interval& t) const {
  switch (shape) {
    case KernelShape::exponentials: return a * exp(-p * t) + b * exp(-q * t);
    case KernelShape::critical: return (a + b * t) * exp(-p * t);
    case KernelShape::oscillatory: return exp(-p * t) * (a * cos(q * t) + b * sin(q * t));
  }
  return Interval::whole();
}

Interval ModalKernel::primitive(const Interval& t) const {
  switch (shape) {
    case KernelShape::exponentials: {
      const Interval first = a * (Interval(1.0) - exp(-p * t)) / p;
      if (exactly_zero(b)) return first;
      return first + b * (Interval(1.0) - exp(-q * t)) / q;
    }
    case KernelShape::critical: {
      const Interval e = exp(-p * t);
      return a * (Interval(1.0) - e) / p + b * (Interval(1.0) - (Interval(1.0) + p * t) * e) / square(p);
    }
    case KernelShape::oscillatory: {
      const Interval e = exp(-p * t), s = sin(q * t), c = cos(q * t);
      const Interval d = square(p) + square(q);
      return (a * (p + e * (q * s - p * c)) + b * (q - e * (p * s + q * c))) / d;
    }
  }
  return Interval::whole();
}

Interval ModalKernel::primitive_at_infinity() const {
  switch (shape) {
    case KernelShape::exponentials: return exactly_zero(b) ? a / p : a / p + b / q;
    case KernelShape::critical: return a / p + b / square(p);
    case KernelShape::oscillatory: return (a * p + b * q) / (square(p) + square(q));
  }
  return Interval::whole();
}

KernelL1::KernelL1(const ModalKernel& kernel) : kernel_(kernel) { build(); }

void KernelL1::build() {
  auto fail = [&](const char* why) {
    covered_ = false;
    reason_ = why;
  };
  const ModalKernel& k = kernel_;
  if (!(k.p.lower() > 0.0)) return fail("kernel rate p ≤ 0: not a stable kernel");
  switch (k.shape) {
    case KernelShape::exponentials: {
      const int sa = certified_sign(k.a);
      if (sa == 0) return fail("kernel coefficient a not certified nonzero");
      if (exactly_zero(k.b)) {
        signs_ = {sa};
        break;
      }
      if (!(k.q.lower() > k.p.upper())) return fail("kernel rates not certified distinct (q > p)");
      // h = e^{−pt}(a + b e^{−(q−p)t}): zero where e^{(q−p)t} = −b/a.
      const Interval r = -k.b / k.a;
      if (r.lower() > 1.0) {
        zones_ = {log(r) / (k.q - k.p)};
        signs_ = {-sa, sa};
      } else if (r.upper() <= 1.0) {
        signs_ = {sa};
      } else {
        return fail("zero of the kernel within rounding of t = 0");
      }
      break;
    }
    case KernelShape::critical: {
      if (exactly_zero(k.b)) {
        const int sa = certified_sign(k.a);
        if (sa == 0) return fail("kernel coefficient a not certified nonzero");
        signs_ = {sa};
        break;
      }
      const int sb = certified_sign(k.b);
      if (sb == 0) return fail("kernel coefficient b not certified nonzero");
      const Interval r = -k.a / k.b;  // a + b t = 0
      if (r.lower() > 0.0) {
        zones_ = {r};
        signs_ = {-sb, sb};
      } else if (r.upper() <= 0.0) {
        signs_ = {sb};
      } else {
        return fail("zero of the kernel within rounding of t = 0");
      }
      break;
    }
    case KernelShape::oscillatory: {
      if (!(k.q.lower() > 0.0)) return fail("oscillatory kernel with ω ≤ 0");
      // a cos x + b sin x = 0 at x_n = π/2 + atan(b/a) + nπ (a ≠ 0), at x_n = (n+1)π (a = 0).
      int s0 = certified_sign(k.a);
      Interval x0;
      if (exactly_zero(k.a)) {
        s0 = certified_sign(k.b);
        x0 = pi_interval();
      } else {
        x0 = pi_interval() / Interval(2.0) + atan(k.b / k.a);
      }
      if (s0 == 0) return fail("kernel coefficients not certified nonzero");
      // Tabulate zeros until the lobes left weigh ρ^N ≤ 1e-18 of the first.
      const double rho_log = (k.p * pi_interval() / k.q).lower();  // −ln ρ, lower end
      const long n_max = std::min<long>(200000, long(std::ceil(18.0 * std::log(10.0) / rho_log)) + 2);
      zones_.reserve(std::size_t(n_max));
      signs_.reserve(std::size_t(n_max) + 1);
      for (long n = 0; n < n_max; ++n) {
        zones_.push_back((x0 + Interval(double(n)) * pi_interval()) / k.q);
        signs_.push_back(n % 2 == 0 ? s0 : -s0);
      }
      signs_.push_back(n_max % 2 == 0 ? s0 : -s0);
      periodic_tail_ = true;
      break;
    }
  }
  for (std::size_t j = 0; j < zones_.size(); ++j) {
    if (!(zones_[j].lower() > 0.0)) return fail("kernel zero not certified positive");
    if (j > 0 && !(zones_[j].lower() > zones_[j - 1].upper())) return fail("kernel zeros not separated");
  }
  // A at each zero: the signed differences of H between consecutive zeros.
  Interval area(0.0), prev_h(0.0);
  at_zone_.reserve(zones_.size());
  for (std::size_t j = 0; j < zones_.size(); ++j) {
    const Interval h = k.primitive(zones_[j]);
    area = area + Interval(double(signs_[j])) * (h - prev_h);
    at_zone_.push_back(area);
    prev_h = h;
  }
  const Interval h_inf = k.primitive_at_infinity();
  if (periodic_tail_) {
    // H(t) − H(∞) = e^{−αt}·(antiperiodic with half-period π/ω): lobe n ≥ N weighs
    // |H(t_N) − H(∞)|(1 + ρ)ρ^{n−N}.
    const Interval rho = exp(-k.p * pi_interval() / k.q);
    norm_ = area + abs(prev_h - h_inf) * (Interval(1.0) + rho) / (Interval(1.0) - rho);
  } else {
    norm_ = area + Interval(double(signs_.back())) * (h_inf - prev_h);
  }
  if (!std::isfinite(norm_.lower()) || !std::isfinite(norm_.upper())) return fail("‖h‖₁ not finite");
  norm_ = Interval(std::max(0.0, norm_.lower()), norm_.upper());
  covered_ = true;
}

Interval KernelL1::cumulative(double s) const {
  if (!covered_) return Interval::whole();
  if (!(s > 0.0)) return Interval(0.0);
  // The first zone whose upper end is ≥ s.
  const auto it = std::lower_bound(zones_.begin(), zones_.end(), s,
                                   [](const Interval& z, double v) { return z.upper() < v; });
  const std::size_t j = std::size_t(it - zones_.begin());
  const Interval hs = kernel_.primitive(Interval(s));
  if (j < zones_.size() && zones_[j].lower() <= s) {
    // s may lie on either side of the zero: ±|H(s) − H(zero)|.
    const double d = abs(hs - kernel_.primitive(zones_[j])).upper();
    return at_zone_[j] + Interval(-d, d);
  }
  if (j == zones_.size() && periodic_tail_) return Interval(at_zone_.back().lower(), norm_.upper());
  const Interval base = j == 0 ? Interval(0.0) : at_zone_[j - 1];
  const Interval h0 = j == 0 ? Interval(0.0) : kernel_.primitive(zones_[j - 1]);
  return base + Interval(double(signs_[j])) * (hs - h0);
}

double KernelL1::integral_upper(double s0, double s1) const {
  if (!covered_) return std::numeric_limits<double>::infinity();
  if (!(s1 > s0)) return 0.0;
  return std::max(0.0, (cumulative(s1) - cumulative(s0)).upper());
}

double KernelL1::envelope_upper(double s) const {
  if (!covered_) return std::numeric_limits<double>::infinity();
  const ModalKernel& k = kernel_;
  const Interval si(std::max(0.0, s));
  switch (k.shape) {
    case KernelShape::exponentials: return (abs(k.a) * exp(-k.p * si) + abs(k.b) * exp(-k.q * si)).upper();
    case KernelShape::critical: {
      // f(s) = (|a| + |b| s)e^{−ps} rises until s* = 1/p − |a|/|b|, then falls.
      const Interval A = abs(k.a), B = abs(k.b);
      auto f = [&](const Interval& x) { return ((A + B * x) * exp(-k.p * x)).upper(); };
      if (exactly_zero(k.b)) return f(si);
      const Interval peak = Interval(1.0) / k.p - A / B;
      if (si.lower() >= peak.upper()) return f(si);
      return f(Interval(std::max(si.lower(), peak.lower()), peak.upper()));
    }
    case KernelShape::oscillatory: return (sqrt(square(k.a) + square(k.b)) * exp(-k.p * si)).upper();
  }
  return std::numeric_limits<double>::infinity();
}

bool ErrorSystemOptions::is_valid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  const auto& g = gains;
  if (!std::isfinite(g.kp) || !std::isfinite(g.ki) || !std::isfinite(g.kd) || !std::isfinite(g.eta))
    return fail("gains must be finite");
  switch (type) {
    case ControllerType::smc_bs:
      if (!(g.eta > 0.0)) return fail("SMC-BS needs η > 0 (e = σ/(s + η))");
      return true;
    case ControllerType::pid_smc:
      if (!(g.kd > 0.0)) return fail("PID-SMC needs kd > 0");
      if (!(g.kp > 0.0)) return fail("PID-SMC needs kp > 0 (kd s² + kp s + ki Hurwitz)");
      if (g.ki < 0.0) return fail("PID-SMC needs ki ≥ 0");
      return true;
    case ControllerType::pfoid_smc_bs: return true;
  }
  return true;
}

namespace {

// The two kernels of a law: g (σ → e) and its derivative g' (σ → ė less the feedthrough).
struct KernelPair {
  ModalKernel error, rate;
  std::string reason;  ///< non-empty: not covered
};

KernelPair pid_kernels(const ChannelGains<double>& gains) {
  const Interval kp(gains.kp), ki(gains.ki), kd(gains.kd);
  KernelPair out;
  if (gains.ki == 0.0) {
    // kd ė + kp e = σ: g = e^{−(kp/kd)t}/kd.
    const Interval p = kp / kd;
    out.error = {KernelShape::exponentials, Interval(1.0) / kd, Interval(0.0), p, Interval(2.0) * p};
    out.rate = {KernelShape::exponentials, -p / kd, Interval(0.0), p, Interval(2.0) * p};
    return out;
  }
  const Interval disc = square(kp) - Interval(4.0) * kd * ki;  // kp² − 4 kd ki
  const Interval two_kd = Interval(2.0) * kd;
  if (disc.lower() > 0.0) {
    // Roots −p1, −p2, p1 < p2: g = (p2 e^{−p2 t} − p1 e^{−p1 t})/(kd (p2 − p1)), p2 − p1 = √disc/kd.
    const Interval root = sqrt(disc);
    const Interval p2 = (kp + root) / two_kd, p1 = Interval(2.0) * ki / (kp + root);
    const Interval& span = root;  // kd (p2 − p1) = √disc
    out.error = {KernelShape::exponentials, -p1 / span, p2 / span, p1, p2};
    out.rate = {KernelShape::exponentials, square(p1) / span, -square(p2) / span, p1, p2};
  } else if (exactly_zero(disc)) {
    // Double root −p, p = kp/(2kd): g = (1 − pt)e^{−pt}/kd, g' = (−2p + p² t)e^{−pt}/kd.
    const Interval p = kp / two_kd;
    out.error = {KernelShape::critical, Interval(1.0) / kd, -p / kd, p, p};
    out.rate = {KernelShape::critical, Interval(-2.0) * p / kd, square(p) / kd, p, p};
  } else if (disc.upper() < 0.0) {
    // −α ± iω: g = e^{−αt}(cos ωt − (α/ω) sin ωt)/kd, g' = e^{−αt}(−2α cos ωt + (α² − ω²)/ω sin ωt)/kd.
    const Interval alpha = kp / two_kd, omega = sqrt(-disc) / two_kd;
    out.error = {KernelShape::oscillatory, Interval(1.0) / kd, -alpha / (kd * omega), alpha, omega};
    out.rate = {KernelShape::oscillatory, Interval(-2.0) * alpha / kd, (square(alpha) - square(omega)) / (kd * omega),
                alpha, omega};
  } else {
    out.reason = "kp² − 4·kd·ki encloses 0 without being 0 (critically damped to rounding)";
  }
  return out;
}

}  // namespace

ErrorSystem error_system(const ErrorSystemOptions& options) {
  ErrorSystem sys;
  if (!options.is_valid(&sys.reason)) return sys;
  KernelPair kernels;
  switch (options.type) {
    case ControllerType::smc_bs: {
      const Interval eta(options.gains.eta);
      kernels.error = {KernelShape::exponentials, Interval(1.0), Interval(0.0), eta, Interval(2.0) * eta};
      kernels.rate = {KernelShape::exponentials, -eta, Interval(0.0), eta, Interval(2.0) * eta};
      sys.free_scale = 1.0;
      sys.feedthrough = Interval(1.0);
      break;
    }
    case ControllerType::pid_smc:
      kernels = pid_kernels(options.gains);
      sys.free_scale = options.gains.kd;
      sys.feedthrough = Interval(1.0) / Interval(options.gains.kd);
      break;
    case ControllerType::pfoid_smc_bs:
      sys.reason = options.reaching == Reaching::second_order
                       ? "PFOID-SMC-BS second-order reaching: outside SPEC §13 (σ is not the sliding variable)"
                       : "PFOID-SMC-BS: the flown SOE surface relates the samples e_k, ė_k through a discrete "
                         "filter bank (exact GL taps plus exponentials); σ → e then needs the inter-sample "
                         "model, not bounded here yet";
      return sys;
  }
  if (!kernels.reason.empty()) {
    sys.reason = kernels.reason;
    return sys;
  }
  sys.error = KernelL1(kernels.error);
  sys.rate = KernelL1(kernels.rate);
  if (!sys.error.covered()) {
    sys.reason = "σ → e kernel: " + sys.error.reason();
    return sys;
  }
  if (!sys.rate.covered()) {
    sys.reason = "σ → ė kernel: " + sys.rate.reason();
    return sys;
  }
  sys.covered = true;
  return sys;
}

std::string ErrorSystem::brief_report() const {
  std::ostringstream os;
  if (!covered) {
    os << "error system: not covered (" << reason << ")";
    return os.str();
  }
  os << "error system: ‖g‖₁ ∈ [" << error.norm().lower() << ", " << error.norm().upper() << "], ‖g'‖₁ ∈ ["
     << rate.norm().lower() << ", " << rate.norm().upper() << "], feedthrough " << feedthrough.upper();
  return os.str();
}

namespace {

/// Why error_bound / error_bound_from cannot answer for these inputs ("" when they can);
/// `time_name` is how the time argument is named in the message.
std::string uncovered_inputs(const ErrorSystem& system, const SigmaBound& sigma, double e0_abs, double time,
                             const char* time_name) {
  if (!system.covered) return "error system not covered: " + system.reason;
  if (!sigma.covered) return "σ bound not covered: " + sigma.reason;
  if (!std::isfinite(e0_abs) || e0_abs < 0.0 || !std::isfinite(time) || time < 0.0)
    return std::string("|e(0)| and ") + time_name + " must be finite and ≥ 0";
  return "";
}

}  // namespace

ErrorBound error_bound(const ErrorSystem& system, const SigmaBound& sigma, double e0_abs, double t) {
  ErrorBound out;
  out.reason = uncovered_inputs(system, sigma, e0_abs, t, "t");
  if (!out.reason.empty()) return out;
  const Interval ti(t);
  // Free responses from e(0) (z(0) = 0).
  const Interval e0 = Interval(system.free_scale) * Interval(e0_abs);
  Interval err = e0 * abs(system.error.kernel().value(ti));
  Interval rate = e0 * abs(system.rate.kernel().value(ti)) + system.feedthrough * Interval(sigma.upper(t));
  // ∫₀ᵗ |g(t − τ)| σ̄(τ) dτ ≤ Σ_k u_k ∫_{t − min(t1, t)}^{t − t0} |g(s)| ds, plus the tail.
  auto add_piece = [&](double level, double t0, double t1) {
    const double end = std::min(t1, t);
    const double s0 = std::max(0.0, (ti - Interval(end)).lower());
    const double s1 = (ti - Interval(t0)).upper();
    err = err + Interval(level) * Interval(system.error.integral_upper(s0, s1));
    rate = rate + Interval(level) * Interval(system.rate.integral_upper(s0, s1));
  };
  for (const SigmaSegment& s : sigma.segments) {
    if (s.t0 >= t) break;
    add_piece(s.upper, s.t0, s.t1);
  }
  if (t > sigma.tail_start) add_piece(sigma.tail_upper, sigma.tail_start, t);
  out.error = err.upper();
  out.error_rate = rate.upper();
  if (!std::isfinite(out.error) || !std::isfinite(out.error_rate)) {
    out.reason = "bound not finite";
    return out;
  }
  out.covered = true;
  return out;
}

ErrorBound error_bound_from(const ErrorSystem& system, const SigmaBound& sigma, double e0_abs, double t_from) {
  ErrorBound out;
  out.reason = uncovered_inputs(system, sigma, e0_abs, t_from, "t_from");
  if (!out.reason.empty()) return out;
  const Interval e0 = Interval(system.free_scale) * Interval(e0_abs);
  const Interval tail(sigma.tail_upper);
  const double sigma_sup = std::max(sigma.upper(t_from), sigma.tail_upper);
  Interval err = e0 * Interval(system.error.envelope_upper(t_from)) + tail * Interval(system.error.norm().upper());
  Interval rate = e0 * Interval(system.rate.envelope_upper(t_from)) + tail * Interval(system.rate.norm().upper()) +
                  system.feedthrough * Interval(sigma_sup);
  // W_k for a kernel: the window of lags [t − t1, t − t0] lies at lags ≥ t_from − t1.
  auto window = [&](const KernelL1& kernel, const SigmaSegment& s) {
    const double lag = std::max(0.0, (Interval(t_from) - Interval(s.t1)).lower());
    const double width = (Interval(s.t1) - Interval(s.t0)).upper();
    const double by_width = (Interval(width) * Interval(kernel.envelope_upper(lag))).upper();
    const double by_tail = (Interval(kernel.norm().upper()) - kernel.cumulative(lag)).upper();
    return std::max(0.0, std::min(by_width, by_tail));
  };
  // Two decompositions of the step bound, both sound; the smaller total is kept.
  // (a) around the tail value σ_T: every step's excess over σ_T, each at its worst t;
  // (b) around v = the step bound at t_from, which σ̄ does not exceed later (it moves
  //     monotonically towards σ∞ ≤ σ_T): only the steps before t_from carry an excess.
  const double v = std::max(sigma.step_upper(t_from), sigma.tail_upper);
  Interval err_b = e0 * Interval(system.error.envelope_upper(t_from)) + Interval(v) * Interval(system.error.norm().upper());
  Interval rate_b = e0 * Interval(system.rate.envelope_upper(t_from)) +
                    Interval(v) * Interval(system.rate.norm().upper()) + system.feedthrough * Interval(sigma_sup);
  for (const SigmaSegment& s : sigma.segments) {
    const double excess = (Interval(s.upper) - tail).upper();
    if (!(excess > 0.0)) continue;
    const double we = window(system.error, s), wr = window(system.rate, s);
    err = err + Interval(excess) * Interval(we);
    rate = rate + Interval(excess) * Interval(wr);
    const double excess_b = (Interval(s.upper) - Interval(v)).upper();
    if (s.t0 < t_from && excess_b > 0.0) {
      err_b = err_b + Interval(excess_b) * Interval(we);
      rate_b = rate_b + Interval(excess_b) * Interval(wr);
    }
  }
  out.error = std::min(err.upper(), err_b.upper());
  out.error_rate = std::min(rate.upper(), rate_b.upper());
  if (!std::isfinite(out.error) || !std::isfinite(out.error_rate)) {
    out.reason = "bound not finite";
    return out;
  }
  out.covered = true;
  return out;
}

}  // namespace qcd::verify::proof
