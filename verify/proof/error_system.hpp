#pragma once
/// SPEC §13 item 2: the tracking error of one channel as an LTI system of its
/// sliding variable, and its rigorous bound from the σ bound of item 1:
///   |e(t)| ≤ |e_0(t)| + ∫₀ᵗ |g(t−τ)|·σ̄(τ) dτ,
///   |ė(t)| ≤ |ė_0(t)| + σ̄(t)/kd + ∫₀ᵗ |g'(t−τ)|·σ̄(τ) dτ,
/// g the impulse response from σ to e, e_0 the free response from e(0).
///
///  * SMC-BS: σ = ė + ηe, so e' = −ηe + σ: g = e^{−ηt}, ‖g‖₁ = 1/η,
///    e_0 = e(0)·g, ė = σ − ηe (feedthrough 1, kernel g' = −η e^{−ηt}).
///  * PID-SMC (core/controllers/pid_smc.hpp, integral from 0):
///    σ = kp e + ki z + kd ė, z' = e, z(0) = 0, so E = s/(kd s² + kp s + ki)·Σ
///    + kd·e(0)·s/(kd s² + kp s + ki): e_0 = kd·e(0)·g, ė = (σ − kp e − ki z)/kd
///    (feedthrough 1/kd, kernel g'). g is a sum of two exponentials
///    (kp² > 4 kd ki), (1 − pt)e^{−pt}/kd (= 4 kd ki exactly) or a damped
///    cosine (kp² < 4 kd ki); ki = 0 leaves e^{−(kp/kd)t}/kd.
///  * PFOID-SMC-BS: not covered (see error_system()).
/// The sampled, held and anti-windup behaviour of the implemented laws is
/// SPEC §13 item 3's (δ), not this model's.
#include <string>
#include <vector>

#include "core/controllers/controller.hpp"
#include "verify/interval.hpp"
#include "verify/proof/sigma_bound.hpp"

namespace qcd::verify::proof {

/// The shapes of an impulse response of a stable LTI system of order ≤ 2.
enum class KernelShape {
  exponentials,  ///< h = a e^{−p t} + b e^{−q t} (q > p when b ≠ 0)
  critical,      ///< h = (a + b t) e^{−p t}
  oscillatory,   ///< h = e^{−p t}(a cos q t + b sin q t), p > 0, q > 0
};

/// h(t), t ≥ 0, with its primitive H(t) = ∫₀ᵗ h in closed form (interval
/// evaluation: every value encloses the exact one).
struct ModalKernel {
  KernelShape shape = KernelShape::exponentials;
  Interval a{0.0}, b{0.0};
  Interval p{1.0}, q{2.0};  ///< rates (oscillatory: p = α, q = ω)
  Interval value(const Interval& t) const;
  /// H(t) = ∫₀ᵗ h. exponentials: a(1 − e^{−pt})/p + b(1 − e^{−qt})/q;
  /// critical: a(1 − E)/p + b(1 − (1 + pt)E)/p², E = e^{−pt}; oscillatory:
  /// a(α + E(ω sin ωt − α cos ωt))/(α²+ω²) + b(ω − E(α sin ωt + ω cos ωt))/(α²+ω²), E = e^{−αt}.
  Interval primitive(const Interval& t) const;
  /// H(∞) (the rates are positive).
  Interval primitive_at_infinity() const;
};

/// ∫|h| of a kernel, rigorously: the zeros of h are enclosed in disjoint
/// zones (closed forms: t = ln(−b/a)/(q − p); t = −a/b; ωt = π/2 + atan(b/a) + nπ),
/// h has a known sign between them, so A(s) = ∫₀ˢ|h| is a signed sum of
/// differences of H; inside a zone the zero itself is the interval.
/// Oscillatory kernels: after the last tabulated zero N the lobes are
/// geometric with ratio ρ = e^{−απ/ω}, so ‖h‖₁ = A(t_N) + |H(t_N) − H(∞)|·(1+ρ)/(1−ρ).
class KernelL1 {
 public:
  KernelL1() = default;
  explicit KernelL1(const ModalKernel& kernel);
  bool covered() const { return covered_; }
  const std::string& reason() const { return reason_; }
  const ModalKernel& kernel() const { return kernel_; }
  /// ‖h‖₁ = ∫₀^∞ |h| (when covered).
  const Interval& norm() const { return norm_; }
  /// A(s) = ∫₀ˢ |h|, s ≥ 0.
  Interval cumulative(double s) const;
  /// An upper bound of ∫_{s0}^{s1} |h|, 0 ≤ s0 ≤ s1.
  double integral_upper(double s0, double s1) const;
  /// An upper bound of sup_{s' ≥ s} |h(s')|: |a|e^{−ps} + |b|e^{−qs};
  /// (|a| + |b|s')e^{−ps'} at s' = max(s, 1/p − |a|/|b|); √(a² + b²)e^{−αs}.
  double envelope_upper(double s) const;
  /// The zone enclosures of the zeros of h on (0, ∞) (tabulated ones).
  const std::vector<Interval>& zeros() const { return zones_; }

 private:
  void build();  // zones, lobe signs, A at the zeros, ‖h‖₁
  ModalKernel kernel_;
  bool covered_ = false;
  std::string reason_;
  std::vector<Interval> zones_;   ///< disjoint, increasing
  std::vector<int> signs_;        ///< sign of h on lobe j (before zone j), size zones + 1
  std::vector<Interval> at_zone_; ///< A at the zero of zone j
  bool periodic_tail_ = false;    ///< oscillatory: zeros beyond the table
  Interval norm_{0.0};
};

struct ErrorSystemOptions {
  ControllerType type = ControllerType::smc_bs;
  Reaching reaching = Reaching::first_order;  ///< PFOID-SMC-BS only
  ChannelGains<double> gains;
  bool is_valid(std::string* error) const;
};

/// The σ → e system of one channel.
struct ErrorSystem {
  bool covered = false;
  std::string reason;   ///< why not covered
  KernelL1 error;       ///< g: σ → e
  KernelL1 rate;        ///< g': σ → ė, besides the feedthrough
  double free_scale = 1.0;   ///< e_0(t) = free_scale·e(0)·g(t), ė_0 = free_scale·e(0)·g'(t)
  Interval feedthrough{1.0}; ///< ė = feedthrough·σ + (g' ∗ σ) + ė_0
  std::string brief_report() const;
};

/// SMC-BS (η > 0) and PID-SMC (kd > 0, kp > 0, ki ≥ 0) as above.
/// PFOID-SMC-BS is not covered: its surface flies the SOE realisation, which
/// relates the samples e_k, ė_k through a discrete filter bank (exact GL
/// weights for the last n0 samples plus the exponentials); σ → e then needs
/// the inter-sample model of e, and its ‖g‖₁ is not bounded here yet. The
/// seed's second-order reaching form is outside SPEC §13 altogether.
ErrorSystem error_system(const ErrorSystemOptions& options);

/// |e(t)| and |ė(t)| bounded, or why not.
struct ErrorBound {
  bool covered = false;
  double error = 0.0;       ///< ≥ |e(t)|
  double error_rate = 0.0;  ///< ≥ |ė(t)|
  std::string reason;
};

/// The convolution bound of SPEC §13 item 2 at time t ≥ 0, with |e(0)| ≤
/// e0_abs and |σ| ≤ σ̄: the piecewise-constant σ̄ (SigmaBound::step_upper)
/// makes the convolution a sum over the steps of step value × ∫|g| over the
/// lags of that step, each an upper bound from KernelL1 (outward rounding).
ErrorBound error_bound(const ErrorSystem& system, const SigmaBound& sigma, double e0_abs, double t);

/// The same bound for every t ≥ t_from at once (what a settle requirement
/// and the time-invariant tail of SPEC §13 item 4 need): with the step
/// bound σ̄ = σ_T + Σ_k (u_k − σ_T)·1[t0_k, t1_k], σ_T the tail value,
///   ∫₀ᵗ |g(t−τ)|σ̄(τ)dτ ≤ σ_T‖g‖₁ + Σ_k max(0, u_k − σ_T)·W_k,
///   W_k = sup_{t ≥ t_from} ∫_{t−t1_k}^{t−t0_k} |g| ≤ (t1_k − t0_k)·sup_{s ≥ t_from − t1_k}|g(s)|
///         (and ≤ ‖g‖₁ − A(t_from − t1_k)),
/// the free part by sup_{s ≥ t_from}|g(s)|, and ė's feedthrough by
/// max(σ̄(t_from), σ_T) (σ̄ moves monotonically towards σ∞). The same with
/// v = max(step bound at t_from, σ_T) in place of σ_T and only the steps
/// before t_from (σ̄ ≤ v after t_from) is a second bound; the smaller is
/// returned. Tight once t_from is past the transient (→ σ∞'s upper end·‖g‖₁);
/// early in the transient each step's worst time is taken separately, so it
/// can lie well above the largest pointwise bound.
ErrorBound error_bound_from(const ErrorSystem& system, const SigmaBound& sigma, double e0_abs, double t_from);

}  // namespace qcd::verify::proof
