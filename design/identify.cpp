#include "design/identify.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "core/integrate.hpp"
#include "core/rigid_body_model.hpp"
#include "core/rotors.hpp"
#include "core/timing.hpp"
#include "design/flatten.hpp"
#include "core/parallel.hpp"
#include "design/robust_stats.hpp"


namespace qcd::design {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr IdentParam kAllParams[] = {IdentParam::T_m, IdentParam::c0,  IdentParam::c1,  IdentParam::c2,
                                     IdentParam::K_tau, IdentParam::Jxx, IdentParam::Jyy, IdentParam::Jzz,
                                     IdentParam::Jr,  IdentParam::m,   IdentParam::tau_bx, IdentParam::tau_by,
                                     IdentParam::tau_bz, IdentParam::delay};
constexpr const char* kSignalNames[4] = {"gyro_x", "gyro_y", "gyro_z", "specific_force_z"};
constexpr const char* kSignalUnits[4] = {"rad/s", "rad/s", "rad/s", "m/s^2"};

template <class T> using RateState = Eigen::Matrix<T, 7, 1>;  // [ω (3), actuator states (4)]

}  // namespace

// ---------------------------------------------------------------- names, checks

std::string_view param_name(IdentParam p) {
  switch (p) {
    case IdentParam::T_m: return "T_m";
    case IdentParam::c0: return "c0";
    case IdentParam::c1: return "c1";
    case IdentParam::c2: return "c2";
    case IdentParam::K_tau: return "K_tau";
    case IdentParam::Jxx: return "Jxx";
    case IdentParam::Jyy: return "Jyy";
    case IdentParam::Jzz: return "Jzz";
    case IdentParam::Jr: return "Jr";
    case IdentParam::m: return "m";
    case IdentParam::tau_bx: return "tau_bx";
    case IdentParam::tau_by: return "tau_by";
    case IdentParam::tau_bz: return "tau_bz";
    case IdentParam::delay: return "delay";
  }
  return "?";
}

bool parse_param(std::string_view text, IdentParam* out) {
  for (IdentParam p : kAllParams)
    if (param_name(p) == text) { *out = p; return true; }
  return false;
}

std::string param_names_list() {
  std::string s;
  for (IdentParam p : kAllParams) s += (s.empty() ? "" : ", ") + std::string(param_name(p));
  return s;
}

std::string_view to_string(LinearSolver s) {
  return s == LinearSolver::sparse_schur ? "sparse_schur" : "sparse_normal_cholesky";
}

bool FlightLog::is_valid(std::string* error) const {
  auto fail = [&](const std::string& m) { if (error) *error = m; return false; };
  const std::size_t n = t.size();
  if (n < 2) return fail("the log holds " + std::to_string(n) + " samples, need at least 2");
  if (gyro.size() != n || specific_force_z.size() != n || command.size() != n)
    return fail("the log's signals have different lengths");
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k]) || !gyro[k].allFinite() || !std::isfinite(specific_force_z[k]) || !command[k].allFinite())
      return fail("sample " + std::to_string(k) + " holds a non-finite value");
    if (k > 0 && !(t[k] > t[k - 1]))
      return fail("time must increase strictly: sample " + std::to_string(k) + " has t = " + std::to_string(t[k]) +
                  " after " + std::to_string(t[k - 1]));
  }
  return true;
}

bool IdentificationOptions::IsValid(std::string* error) const {
  std::ostringstream msg;
  auto check = [&](bool ok, const std::string& what) { if (!ok) msg << (msg.tellp() > 0 ? "; " : "") << what; };
  check(vehicle.actuator.kind == ActuatorKind::command, "the vehicle's actuator must be of kind 'command'");
  check(int(free.size()) <= kMaxFreeParameters, "at most " + std::to_string(kMaxFreeParameters) + " free parameters");
  for (std::size_t i = 0; i < free.size(); ++i) {
    const FreeParameter& f = free[i];
    const std::string name(param_name(f.id));
    for (std::size_t j = 0; j < i; ++j) check(free[j].id != f.id, "parameter " + name + " is freed twice");
    const double x0 = std::isnan(f.initial) ? get_param(vehicle, terms, f.id) : f.initial;
    check(std::isfinite(x0), name + ": initial value must be finite");
    if (f.id == IdentParam::delay) check(x0 >= 0.0, "delay: initial value must be >= 0");
    check(f.lower < f.upper, name + ": lower bound must be below the upper bound");
    check(x0 >= f.lower && x0 <= f.upper, name + ": initial value " + std::to_string(x0) + " outside its bounds");
    check(f.prior_std >= 0.0 && std::isfinite(f.prior_std), name + ": prior std must be finite and >= 0");
    if (f.prior_std > 0.0) check(std::isfinite(f.prior_mean), name + ": a prior needs a finite mean");
  }
  bool tm_free = false;
  for (const auto& f : free) tm_free = tm_free || f.id == IdentParam::T_m;
  check(tm_free || vehicle.actuator.motor_lag > 0.0, "the rotor lag T_m must be > 0 (or free)");
  for (std::size_t w = 0; w < windows.size(); ++w)
    check(windows[w].first < windows[w].second, "window " + std::to_string(w + 1) + " must have t0 < t1");
  check(segment_length > 0.0 && std::isfinite(segment_length), "segment_length must be > 0");
  check(gap_factor > 1.0, "gap_factor must be > 1");
  check(min_segment_samples >= 2, "min_segment_samples must be >= 2");
  check(loss_scale > 0.0, "loss scale must be > 0");
  check(max_iterations >= 0, "max_iterations must be >= 0");
  check(num_threads >= 1, "num_threads must be >= 1");
  check(terms.torque_bias.allFinite(), "the torque bias must be finite");
  check(std::isfinite(terms.delay) && terms.delay >= 0.0, "the command delay must be finite and >= 0");
  check(first_stage_iterations >= 1, "first_stage_iterations must be >= 1");
  check(rank_tolerance > 0.0 && rank_tolerance < 1.0, "rank_tolerance must lie in (0, 1)");
  for (int i = 0; i < 4; ++i)
    check(std::isnan(noise_sigma(i)) || noise_sigma(i) > 0.0, "a given noise sigma must be > 0");
  if (msg.tellp() > 0) {
    if (error) *error = msg.str();
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- segments, noise

double median_step(const FlightLog& log) {
  std::vector<double> dt;
  dt.reserve(log.size());
  for (std::size_t k = 1; k < log.size(); ++k) dt.push_back(log.t[k] - log.t[k - 1]);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

std::vector<Segment> cut_segments(const FlightLog& log, const IdentificationOptions& opt) {
  std::vector<Segment> out;
  const std::size_t n = log.size();
  if (n < 2) return out;
  const double gap = opt.gap_factor * median_step(log);
  std::vector<std::pair<double, double>> windows = opt.windows;
  if (windows.empty()) windows.emplace_back(log.t.front(), log.t.back());
  auto motors_on = [&](std::size_t k) { return log.command[k].maxCoeff() > 0.0; };
  for (int w = 0; w < int(windows.size()); ++w) {
    const auto [t0, t1] = windows[w];
    std::size_t k = std::lower_bound(log.t.begin(), log.t.end(), t0) - log.t.begin();
    while (k < n && log.t[k] <= t1) {
      if (!motors_on(k)) { ++k; continue; }
      // A run: consecutive samples with motors on and no gap.
      std::size_t e = k + 1;
      while (e < n && log.t[e] <= t1 && motors_on(e) && log.t[e] - log.t[e - 1] <= gap) ++e;
      const double length = log.t[e - 1] - log.t[k];
      const int pieces = std::max(1, int(std::lround(length / opt.segment_length)));
      std::size_t b = k;
      for (int i = 1; i <= pieces; ++i) {
        const double t_end = log.t[k] + length * i / pieces;
        std::size_t s = b;
        if (i == pieces) {
          s = e;
        } else {
          while (s < e && log.t[s] < t_end) ++s;
        }
        if (s - b >= std::size_t(opt.min_segment_samples)) out.push_back({b, s, w});
        b = s;
      }
      k = e;
    }
  }
  return out;
}

double estimate_noise_sigma(const std::vector<std::vector<double>>& pieces) {
  std::vector<double> d2;
  for (const auto& x : pieces)
    for (std::size_t k = 1; k + 1 < x.size(); ++k) d2.push_back(x[k + 1] - 2.0 * x[k] + x[k - 1]);
  if (d2.empty()) return 0.0;
  return detail::normal_mad(&d2) / std::sqrt(6.0);
}

// ---------------------------------------------------------------- the model

namespace {

/// Integrates one segment of the rotational part of SPEC §2's rigid-body
/// model, J ω̇ = τ + τ_b − ω × Jω + Jr·ω × (0, 0, Ω̄), with the `command`
/// actuator over the logged steps, the (delayed) logged command held from
/// each sample to the next. The first-order lag is linear, so the actuator
/// states are advanced exactly (a ← u + (a − u)·e^{−h/T_m}, also at the half
/// step); the body rates by RK4 with those exact actuator states at the
/// stage times. Calls visit(k, state at t_k, accelerometer z at t_k), the
/// accelerometer z being SPEC §2's specific_force at level attitude without
/// external force, Σ f_i / m.
template <class T, class Visit>
void simulate_segment(const QuadParamsTpl<T>& p, const ModelTermsTpl<T>& terms, bool delayed, const FlightLog& log,
                      const Segment& seg, const RateState<T>& x0, Visit&& visit) {
  // wrench_matrix(layout) rows τx = Σ y_i f_i, τy = −Σ x_i f_i, τz = K_τ Σ spin_i f_i, with the
  // (fixed) rotor positions and spins as doubles; Ω̄ = omega_max Σ spin_i a_i (rotor_speeds, net_rotor_speed).
  Vec4<double> arm_y, arm_x, spin;
  for (int i = 0; i < 4; ++i) {
    arm_y(i) = value_of(p.layout.rotors[i].position(1));
    arm_x(i) = -value_of(p.layout.rotors[i].position(0));
    spin(i) = double(p.layout.rotors[i].spin);
  }
  const Vec3<T> j(p.Jxx, p.Jyy, p.Jzz);
  const Vec3<T> j_inv(T(1) / p.Jxx, T(1) / p.Jyy, T(1) / p.Jzz);
  const T inv_tm = T(1) / p.actuator.motor_lag;
  const T inv_m = T(1) / p.m;
  struct Forces {
    Vec3<T> torque;
    T omega_bar, thrust;
  };
  const auto forces = [&](const Vec4<T>& a) {
    const Vec4<T> f = rotor_thrusts(p.actuator, a);
    Forces out;
    out.torque(0) = arm_y(0) * f(0) + arm_y(1) * f(1) + arm_y(2) * f(2) + arm_y(3) * f(3) + terms.torque_bias(0);
    out.torque(1) = arm_x(0) * f(0) + arm_x(1) * f(1) + arm_x(2) * f(2) + arm_x(3) * f(3) + terms.torque_bias(1);
    out.torque(2) = p.layout.yaw_per_thrust * (spin(0) * f(0) + spin(1) * f(1) + spin(2) * f(2) + spin(3) * f(3)) +
                    terms.torque_bias(2);
    out.omega_bar = p.actuator.omega_max * (spin(0) * a(0) + spin(1) * a(1) + spin(2) * a(2) + spin(3) * a(3));
    out.thrust = f(0) + f(1) + f(2) + f(3);
    return out;
  };
  const auto rate_dot = [&](const Vec3<T>& w, const Forces& F) {
    const Vec3<T> jw = j.cwiseProduct(w);
    const Vec3<T> total = F.torque - w.cross(jw) + p.Jr * Vec3<T>(w(1) * F.omega_bar, -w(0) * F.omega_bar, T(0));
    return Vec3<T>(total.cwiseProduct(j_inv));
  };
  Vec3<T> w = x0.template head<3>();
  Vec4<T> a = x0.template tail<4>();
  Forces f0 = forces(a);
  RateState<T> x;
  for (std::size_t k = seg.begin; k < seg.end; ++k) {
    x << w, a;
    visit(k, x, T(f0.thrust * inv_m));
    if (k + 1 == seg.end) break;
    const Vec4<T> u = delayed ? delayed_command(log, k, terms.delay) : Vec4<T>(log.command[k].template cast<T>());
    const double h = log.t[k + 1] - log.t[k];
    using std::exp;
    const T e_half = exp(T(-0.5 * h) * inv_tm);
    const Vec4<T> du = a - u;
    const Forces fm = forces(Vec4<T>(u + du * e_half));
    const Vec4<T> a_end = u + du * (e_half * e_half);
    const Forces f1 = forces(a_end);
    const T hh(0.5 * h), hf(h);
    const Vec3<T> k1 = rate_dot(w, f0);
    const Vec3<T> k2 = rate_dot(Vec3<T>(w + hh * k1), fm);
    const Vec3<T> k3 = rate_dot(Vec3<T>(w + hh * k2), fm);
    const Vec3<T> k4 = rate_dot(Vec3<T>(w + hf * k3), f1);
    w += T(h / 6.0) * (k1 + T(2) * k2 + T(2) * k3 + k4);
    a = a_end;
    f0 = f1;
  }
}

/// The square-root form of the robust loss applied to one whitened residual:
/// r̃² = ρ(r²) with ρ Ceres' HuberLoss / CauchyLoss of scale c, sign kept.
template <class T>
T robustify(const T& r, RobustLoss kind, double c) {
  using std::abs;
  using std::log;
  using std::sqrt;
  const double v = std::abs(value_of(r));
  switch (kind) {
    case RobustLoss::none: return r;
    case RobustLoss::huber: {
      if (v <= c) return r;
      const T s = sqrt(T(2.0 * c) * abs(r) - T(c * c));
      return value_of(r) >= 0.0 ? s : T(-s);
    }
    case RobustLoss::cauchy: {
      if (v < 1e-150) return r;
      const T s = T(c) * sqrt(log(T(1.0) + r * r / T(c * c)));
      return value_of(r) >= 0.0 ? s : T(-s);
    }
  }
  return r;
}

/// What every segment cost shares.
struct ModelContext {
  const FlightLog* log = nullptr;
  QuadParams base;                  ///< fixed parameter values
  ModelTerms base_terms;            ///< fixed model-term values
  bool delayed = false;             ///< the delay is free or nonzero
  std::vector<IdentParam> free;     ///< free parameters, in block order
  std::vector<double> scale;        ///< parameter = θ·scale
  Vec4<double> sigma;               ///< whitening noise levels
  RobustLoss loss = RobustLoss::huber;
  double loss_scale = 3.0;
};

/// Output-error residuals of one shooting segment: parameter blocks
/// [segment state (ω, actuator states), θ_1, …, θ_n], 4 residuals per sample.
class SegmentCost final : public ceres::CostFunction {
 public:
  SegmentCost(const ModelContext* ctx, Segment seg) : ctx_(ctx), seg_(seg) {
    set_num_residuals(int(4 * (seg.end - seg.begin)));
    mutable_parameter_block_sizes()->push_back(7);
    for (std::size_t i = 0; i < ctx->free.size(); ++i) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!jacobians) return evaluate<double, 0>(parameters, residuals, nullptr);
    // Three Jet widths (segment state + up to 4, 8 or 10 parameters) keep
    // the compile cost of this file low; unused derivative lanes stay zero.
    const std::size_t n = ctx_->free.size();
    if (n <= 4) return evaluate<ceres::Jet<double, 11>, 11>(parameters, residuals, jacobians);
    if (n <= 8) return evaluate<ceres::Jet<double, 15>, 15>(parameters, residuals, jacobians);
    if (n <= 11) return evaluate<ceres::Jet<double, 18>, 18>(parameters, residuals, jacobians);
    if (n <= std::size_t(kMaxFreeParameters)) return evaluate<ceres::Jet<double, 21>, 21>(parameters, residuals, jacobians);
    return false;
  }

  /// Predicted gyro and specific force at every sample (double), for statistics and plots.
  void predict(const double* state, const std::vector<double>& theta, std::vector<Vec4<double>>* out) const {
    QuadParams p = ctx_->base;
    ModelTerms terms = ctx_->base_terms;
    for (std::size_t i = 0; i < ctx_->free.size(); ++i) set_param(&p, &terms, ctx_->free[i], theta[i] * ctx_->scale[i]);
    RateState<double> x0;
    for (int i = 0; i < 7; ++i) x0(i) = state[i];
    simulate_segment(p, terms, ctx_->delayed, *ctx_->log, seg_, x0, [&](std::size_t, const RateState<double>& x, double sf) {
      out->emplace_back(x(0), x(1), x(2), sf);
    });
  }

 private:
  template <class T, int N>
  // flatten: the Jet arithmetic inlined into one body (GCC otherwise calls each
  // 18-lane Eigen assignment as a function; measured 14 Dec 2026, see bench/RESULTS.md).
  QCD_FLATTEN bool evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
    const std::size_t nfree = ctx_->free.size();
    QuadParamsTpl<T> p = ctx_->base.template cast<T>();
    ModelTermsTpl<T> terms = ctx_->base_terms.template cast<T>();
    for (std::size_t i = 0; i < nfree; ++i) {
      T v(parameters[1 + i][0] * ctx_->scale[i]);
      if constexpr (N > 0) v.v[7 + i] = ctx_->scale[i];
      set_param(&p, &terms, ctx_->free[i], v);
    }
    RateState<T> x0;
    for (int i = 0; i < 7; ++i) {
      x0(i) = T(parameters[0][i]);
      if constexpr (N > 0) x0(i).v[i] = 1.0;
    }
    const FlightLog& log = *ctx_->log;
    bool finite = true;
    simulate_segment(p, terms, ctx_->delayed, log, seg_, x0, [&](std::size_t k, const RateState<T>& x, const T& sf) {
      const int row0 = int(4 * (k - seg_.begin));
      T r[4];
      for (int a = 0; a < 3; ++a) r[a] = (x(a) - T(log.gyro[k](a))) / T(ctx_->sigma(a));
      r[3] = (sf - T(log.specific_force_z[k])) / T(ctx_->sigma(3));
      for (int j = 0; j < 4; ++j) {
        const T rr = robustify(r[j], ctx_->loss, ctx_->loss_scale);
        const int row = row0 + j;
        if constexpr (N == 0) {
          residuals[row] = rr;
          finite = finite && std::isfinite(rr);
        } else {
          residuals[row] = rr.a;
          finite = finite && std::isfinite(rr.a);
          if (jacobians[0])
            for (int c = 0; c < 7; ++c) jacobians[0][row * 7 + c] = rr.v[c];
          for (std::size_t i = 0; i < nfree; ++i)
            if (jacobians[1 + i]) jacobians[1 + i][row] = rr.v[7 + i];
        }
      }
    });
    return finite;
  }

  const ModelContext* ctx_;
  Segment seg_;
};

/// Gaussian prior (value − mean)/std on one scaled parameter.
class PriorCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  PriorCost(double scale, double mean, double std) : scale_(scale), mean_(mean), std_(std) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = (parameters[0][0] * scale_ - mean_) / std_;
    if (jacobians && jacobians[0]) jacobians[0][0] = scale_ / std_;
    return true;
  }

 private:
  double scale_, mean_, std_;
};

class ProgressCallback final : public ceres::IterationCallback {
 public:
  ProgressCallback(bool print, const std::atomic<bool>* interrupt, bool* partial)
      : print_(print), interrupt_(interrupt), partial_(partial) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (print_)
      std::fprintf(stderr, "identify: iteration %3d  cost %.6e  change %+.3e  |gradient| %.3e  |step| %.3e  %.2f s\n",
                   s.iteration, s.cost, -s.cost_change, s.gradient_max_norm, s.step_norm, s.cumulative_time_in_seconds);
    if (interrupt_ && interrupt_->load()) {
      *partial_ = true;
      if (print_) std::fprintf(stderr, "identify: interrupted, keeping the best iterate so far\n");
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  bool print_;
  const std::atomic<bool>* interrupt_;
  bool* partial_;
};

/// Every segment's residuals and Jacobians, evaluated before Ceres asks for
/// them, on `threads` threads, each segment into its own slot. Ceres then runs
/// on one thread and sums the blocks in its fixed order, so the result has the
/// same bits for any thread count and any scheduling (Ceres' own threaded
/// evaluation sums the per-thread costs and gradients in the order the threads
/// finish).
class SegmentCache final : public ceres::EvaluationCallback {
 public:
  SegmentCache(std::vector<const SegmentCost*> costs, std::vector<std::vector<const double*>> params, int threads)
      : costs_(std::move(costs)), params_(std::move(params)), threads_(std::max(threads, 1)), entries_(costs_.size()) {}

  void PrepareForEvaluation(bool jacobians, bool new_point) override {
    if (!new_point && valid_ && (!jacobians || with_jacobians_)) return;
    parallel_for(int(costs_.size()), threads_, [&](int s) { fill(std::size_t(s), jacobians); });
    valid_ = true;
    with_jacobians_ = jacobians;
  }

  /// Forgets the cached values (after the whitening levels change).
  void invalidate() { valid_ = false; }

  /// Copies segment s's cached values when they were computed at `parameters`
  /// (and with Jacobians if asked); false when the caller must evaluate.
  bool lookup(std::size_t s, double const* const* parameters, double* residuals, double** jacobians) const {
    if (!valid_ || (jacobians && !with_jacobians_)) return false;
    const Entry& e = entries_[s];
    const std::size_t n = params_[s].size();
    for (std::size_t b = 0; b < n; ++b) {
      const std::size_t size = b == 0 ? 7 : 1;
      if (std::memcmp(parameters[b], &e.at[b == 0 ? 0 : 6 + b], size * sizeof(double)) != 0) return false;
    }
    if (!e.ok) return true;  // evaluated here and failed: the caller reports failure
    std::copy(e.residuals.begin(), e.residuals.end(), residuals);
    if (jacobians)
      for (std::size_t b = 0; b < n; ++b)
        if (jacobians[b]) std::copy(e.jacobians[b].begin(), e.jacobians[b].end(), jacobians[b]);
    return true;
  }
  bool ok(std::size_t s) const { return entries_[s].ok; }

 private:
  struct Entry {
    std::vector<double> at, residuals;
    std::vector<std::vector<double>> jacobians;
    bool ok = false;
  };

  void fill(std::size_t s, bool jacobians) {
    Entry& e = entries_[s];
    const std::vector<const double*>& p = params_[s];
    const std::size_t rows = std::size_t(costs_[s]->num_residuals());
    e.at.assign(p[0], p[0] + 7);
    for (std::size_t b = 1; b < p.size(); ++b) e.at.push_back(*p[b]);
    e.residuals.resize(rows);
    std::vector<double*> jac(p.size());
    if (jacobians) {
      e.jacobians.resize(p.size());
      for (std::size_t b = 0; b < p.size(); ++b) {
        e.jacobians[b].resize(rows * (b == 0 ? 7 : 1));
        jac[b] = e.jacobians[b].data();
      }
    }
    e.ok = costs_[s]->Evaluate(p.data(), e.residuals.data(), jacobians ? jac.data() : nullptr);
  }

  std::vector<const SegmentCost*> costs_;
  std::vector<std::vector<const double*>> params_;
  int threads_;
  std::vector<Entry> entries_;
  bool valid_ = false, with_jacobians_ = false;
};

/// A segment's cost as Ceres sees it: the cached values when they match the
/// point asked for, the segment's own evaluation otherwise.
class CachedSegmentCost final : public ceres::CostFunction {
 public:
  CachedSegmentCost(const SegmentCache* cache, std::size_t index, const SegmentCost* cost)
      : cache_(cache), index_(index), cost_(cost) {
    set_num_residuals(cost->num_residuals());
    *mutable_parameter_block_sizes() = cost->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (cache_->lookup(index_, parameters, residuals, jacobians)) return cache_->ok(index_);
    return cost_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  const SegmentCache* cache_;
  std::size_t index_;
  const SegmentCost* cost_;
};

/// The vehicle and model terms with the free parameters at their start values.
QuadParams start_vehicle(const IdentificationOptions& opt) {
  QuadParams p = opt.vehicle;
  ModelTerms m = opt.terms;
  for (const auto& f : opt.free)
    if (!std::isnan(f.initial)) set_param(&p, &m, f.id, f.initial);
  return p;
}
ModelTerms start_terms(const IdentificationOptions& opt) {
  QuadParams p = opt.vehicle;
  ModelTerms m = opt.terms;
  for (const auto& f : opt.free)
    if (!std::isnan(f.initial)) set_param(&p, &m, f.id, f.initial);
  return m;
}

/// Lagged commands over the whole log (exact zero-order-hold lag), restarted
/// at the command after every gap and every all-motors-off sample.
/// The delayed held command of every log step (delayed_command).
/// Only samples [lo, hi) are computed (the others hold the logged command).
std::vector<Vec4<double>> delayed_commands(const FlightLog& log, double delay, std::size_t lo = 0,
                                           std::size_t hi = std::numeric_limits<std::size_t>::max()) {
  std::vector<Vec4<double>> u = log.command;
  for (std::size_t k = lo; k < std::min(hi, log.size()); ++k) u[k] = delayed_command(log, k, delay);
  return u;
}
/// The same with the delayed commands `u` given; samples [lo, hi) only, the
/// lag started at lo (the caller leaves enough samples before its data).
std::vector<Vec4<double>> lagged_commands(const FlightLog& log, const std::vector<Vec4<double>>& u, double time_constant,
                                          double gap, std::size_t lo = 0,
                                          std::size_t hi = std::numeric_limits<std::size_t>::max()) {
  std::vector<Vec4<double>> a(log.size(), Vec4<double>::Zero());
  for (std::size_t k = lo; k < std::min(hi, log.size()); ++k) {
    if (k == lo || log.t[k] - log.t[k - 1] > gap || log.command[k - 1].maxCoeff() <= 0.0) {
      a[k] = u[k];
      continue;
    }
    const double alpha = std::exp(-(log.t[k] - log.t[k - 1]) / time_constant);
    a[k] = u[k - 1] + alpha * (a[k - 1] - u[k - 1]);
  }
  return a;
}
std::vector<Vec4<double>> lagged_commands(const FlightLog& log, double time_constant, double gap, double delay = 0.0) {
  return lagged_commands(log, delayed_commands(log, delay), time_constant, gap);
}

double scale_for(const FreeParameter& f, double x0, const QuadParams& p) {
  if (std::abs(x0) > 0.0) return std::abs(x0);
  if (f.prior_std > 0.0) return f.prior_std;
  if (std::isfinite(f.lower) && std::isfinite(f.upper)) return 0.5 * (f.upper - f.lower);
  if (f.id == IdentParam::c0) return std::max(0.01 * (std::abs(p.actuator.c1) + std::abs(p.actuator.c2)), 1e-6);
  // A torque bias of 1 % of hover thrust on the arm; a delay of 10 ms.
  if (f.id == IdentParam::tau_bx || f.id == IdentParam::tau_by || f.id == IdentParam::tau_bz)
    return std::max(0.01 * p.m * p.g * p.l, 1e-9);
  if (f.id == IdentParam::delay) return 0.01;
  return 1.0;
}

bool is_free(const IdentificationOptions& opt, IdentParam id) {
  for (const auto& f : opt.free)
    if (f.id == id) return true;
  return false;
}
const FreeParameter* find_free(const IdentificationOptions& opt, IdentParam id) {
  for (const auto& f : opt.free)
    if (f.id == id) return &f;
  return nullptr;
}

double clamp_to(const IdentificationOptions& opt, IdentParam id, double v) {
  const FreeParameter* f = find_free(opt, id);
  if (!f) return v;
  const double span = std::isfinite(f->upper - f->lower) ? 1e-9 * (f->upper - f->lower) : 0.0;
  return std::clamp(v, f->lower + span, f->upper - span);
}

}  // namespace

// ---------------------------------------------------------------- equation error

QuadParams equation_error_estimate(const FlightLog& log, const std::vector<Segment>& segments,
                                   const IdentificationOptions& opt, ModelTerms* terms_out) {
  QuadParams p = start_vehicle(opt);
  ModelTerms terms = start_terms(opt);
  if (terms_out) *terms_out = terms;
  if (segments.empty()) return p;
  const double gap = opt.gap_factor * median_step(log);
  const bool tm_free = is_free(opt, IdentParam::T_m);
  const bool delay_free = is_free(opt, IdentParam::delay);
  const IdentParam cs[3] = {IdentParam::c0, IdentParam::c1, IdentParam::c2};
  std::vector<int> c_free;
  for (int j = 0; j < 3; ++j)
    if (is_free(opt, cs[j])) c_free.push_back(j);

  // 1. Thrust: m·a_z = Σ_i (c0 + c1 a_i + c2 a_i²), a the delayed, lagged command.
  // The delayed commands of the last delay asked for (the searches below
  // refit T_m many times per delay).
  // Only the samples of the segments and a warm-up of 10 T_m before them
  // (e^-10 of the lag's start value left) are computed.
  std::size_t data_hi = 0;
  for (const auto& s : segments) data_hi = std::max(data_hi, s.end);
  const double t_first = log.t[segments.front().begin];
  auto index_before = [&](double t) {
    return std::size_t(std::lower_bound(log.t.begin(), log.t.end(), t) - log.t.begin());
  };
  const std::size_t u_lo = index_before(t_first - 5.2);
  double cached_delay = terms.delay;
  std::vector<Vec4<double>> cached_u = delayed_commands(log, cached_delay, u_lo, data_hi);
  auto commands_for = [&](double delay) -> const std::vector<Vec4<double>>& {
    if (delay != cached_delay) {
      cached_delay = delay;
      cached_u = delayed_commands(log, delay, u_lo, data_hi);
    }
    return cached_u;
  };
  auto lag_for = [&](double tm, double delay) {
    return lagged_commands(log, commands_for(delay), tm, gap, index_before(t_first - 10.0 * tm - 0.1), data_hi);
  };
  auto fit_thrust = [&](double tm, double delay, Vec3<double>* c_out) {
    const auto a = lag_for(tm, delay);
    Vec3<double> c(p.actuator.c0, p.actuator.c1, p.actuator.c2);
    std::vector<std::array<double, 4>> rows;  // basis 4, Σa, Σa², target
    for (const auto& s : segments)
      for (std::size_t k = s.begin; k < s.end; ++k)
        rows.push_back({4.0, a[k].sum(), a[k].squaredNorm(), p.m * log.specific_force_z[k]});
    std::vector<double> w(rows.size(), 1.0);
    double sse = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      if (!c_free.empty()) {
        Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(long(c_free.size()), long(c_free.size()));
        Eigen::VectorXd atb = Eigen::VectorXd::Zero(long(c_free.size()));
        for (std::size_t r = 0; r < rows.size(); ++r) {
          double y = rows[r][3];
          for (int j = 0; j < 3; ++j)
            if (std::find(c_free.begin(), c_free.end(), j) == c_free.end()) y -= c(j) * rows[r][j];
          for (std::size_t u = 0; u < c_free.size(); ++u) {
            atb(long(u)) += w[r] * rows[r][c_free[u]] * y;
            for (std::size_t v = 0; v < c_free.size(); ++v)
              ata(long(u), long(v)) += w[r] * rows[r][c_free[u]] * rows[r][c_free[v]];
          }
        }
        const Eigen::VectorXd sol = ata.completeOrthogonalDecomposition().solve(atb);
        for (std::size_t u = 0; u < c_free.size(); ++u) c(c_free[u]) = sol(long(u));
      }
      // Residuals and a Huber-type reweighting for the second pass.
      std::vector<double> res(rows.size());
      for (std::size_t r = 0; r < rows.size(); ++r)
        res[r] = rows[r][3] - (c(0) * rows[r][0] + c(1) * rows[r][1] + c(2) * rows[r][2]);
      sse = detail::huber_reweight(res, &w);
    }
    *c_out = c;
    return sse;
  };
  // T_m by a log grid and a golden-section refinement of the thrust fit.
  auto search_tm = [&](double delay, int n_grid, int n_golden) {
    double tm = p.actuator.motor_lag;
    Vec3<double> c;
    if (!tm_free) return tm;
    const FreeParameter* f = find_free(opt, IdentParam::T_m);
    const double lo = std::max(f->lower, 1e-3), hi = std::min(f->upper, 0.5);
    if (!(lo < hi)) return tm;
    double best = std::numeric_limits<double>::infinity();
    int best_i = 0;
    std::vector<double> grid(static_cast<std::size_t>(n_grid));
    for (int i = 0; i < n_grid; ++i) {
      grid[std::size_t(i)] = lo * std::pow(hi / lo, double(i) / (n_grid - 1));
      const double e = fit_thrust(grid[std::size_t(i)], delay, &c);
      if (e < best) { best = e; best_i = i; }
    }
    double a = std::log(grid[std::size_t(std::max(best_i - 1, 0))]);
    double b = std::log(grid[std::size_t(std::min(best_i + 1, n_grid - 1))]);
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = b - g * (b - a), x2 = a + g * (b - a);
    double f1 = fit_thrust(std::exp(x1), delay, &c), f2 = fit_thrust(std::exp(x2), delay, &c);
    for (int it = 0; it < n_golden; ++it) {
      if (f1 < f2) { b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = fit_thrust(std::exp(x1), delay, &c); }
      else { a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = fit_thrust(std::exp(x2), delay, &c); }
    }
    tm = std::exp(0.5 * (a + b));
    if (fit_thrust(tm, delay, &c) > best) tm = grid[std::size_t(best_i)];
    return tm;
  };
  auto set_thrust = [&](QuadParams* q, double tm, const Vec3<double>& c) {
    if (tm_free) q->actuator.motor_lag = clamp_to(opt, IdentParam::T_m, tm);
    for (int j : c_free) {
      const double v = clamp_to(opt, cs[j], c(j));
      if (j == 0) q->actuator.c0 = v;
      if (j == 1) q->actuator.c1 = v;
      if (j == 2) q->actuator.c2 = v;
    }
  };

  // 2. Torques: J ω̇ + ω × Jω − Jr ω × (0, 0, Ω̄) − τ_b = τ, linear in
  // q = (Jxx, Jyy, Jzz, K_τ, Jr, τ_bx, τ_by, τ_bz).
  constexpr int kQ = 8;
  using QVec = Eigen::Matrix<double, kQ, 1>;
  const IdentParam qs[kQ] = {IdentParam::Jxx,    IdentParam::Jyy,    IdentParam::Jzz,    IdentParam::K_tau,
                             IdentParam::Jr,     IdentParam::tau_bx, IdentParam::tau_by, IdentParam::tau_bz};
  std::vector<int> q_free;
  for (int j = 0; j < kQ; ++j)
    if (is_free(opt, qs[j])) q_free.push_back(j);
  // The smoothed rates and their local-regression derivatives (independent of the parameters).
  struct RateSample { std::size_t k; Vec3<double> w, wd; };
  std::vector<RateSample> rates;
  if (!q_free.empty()) {
    const int half = 8;  // local-regression half-width (samples)
    for (const auto& s : segments) {
      for (std::size_t k = s.begin; k < s.end; ++k) {
        const std::size_t lo = k >= s.begin + half ? k - half : s.begin;
        const std::size_t hi = std::min(k + half + 1, s.end);
        if (hi - lo < 5) continue;
        double tm_mean = 0.0;
        Vec3<double> w_mean = Vec3<double>::Zero();
        for (std::size_t j = lo; j < hi; ++j) { tm_mean += log.t[j]; w_mean += log.gyro[j]; }
        tm_mean /= double(hi - lo);
        w_mean /= double(hi - lo);
        double stt = 0.0;
        Vec3<double> stw = Vec3<double>::Zero();
        for (std::size_t j = lo; j < hi; ++j) {
          stt += (log.t[j] - tm_mean) * (log.t[j] - tm_mean);
          stw += (log.t[j] - tm_mean) * (log.gyro[j] - w_mean);
        }
        const Vec3<double> wd = stw / stt;
        rates.push_back({k, w_mean + wd * (log.t[k] - tm_mean), wd});
      }
    }
  }
  const QVec q0 = [&] {
    QVec v;
    v << p.Jxx, p.Jyy, p.Jzz, p.layout.yaw_per_thrust, p.Jr, terms.torque_bias(0), terms.torque_bias(1),
        terms.torque_bias(2);
    return v;
  }();
  QVec qscale;
  for (int j = 0; j < kQ; ++j) {
    const FreeParameter* f = find_free(opt, qs[j]);
    qscale(j) = std::abs(q0(j)) > 0 ? std::abs(q0(j)) : (f ? scale_for(*f, 0.0, p) : 1e-8);
  }
  // Returns the (robust) weighted sum of squares and sets *q_out.
  auto fit_torque = [&](const QuadParams& pt, double delay, QVec* q_out) {
    *q_out = q0;
    if (rates.empty()) return 0.0;
    const auto a = lag_for(pt.actuator.motor_lag, delay);
    QuadParams p_unit_yaw = pt;
    p_unit_yaw.layout.yaw_per_thrust = 1.0;
    const Mat4<double> mix = wrench_matrix(p_unit_yaw.layout);
    struct Row { QVec coef; double rhs; int axis; };
    std::vector<Row> rows;
    rows.reserve(3 * rates.size());
    for (const auto& rs : rates) {
      const Vec3<double>& w = rs.w;
      const Vec3<double>& wd = rs.wd;
      const Vec4<double> f = rotor_thrusts(pt.actuator, a[rs.k]);
      const Vec4<double> wrench = mix * f;  // τz per unit K_τ
      const double ob = net_rotor_speed(pt.layout, rotor_speeds(pt.actuator, a[rs.k]));
      Row rx, ry, rz;
      rx.coef << wd(0), -w(1) * w(2), w(1) * w(2), 0.0, -w(1) * ob, -1.0, 0.0, 0.0;
      ry.coef << w(2) * w(0), wd(1), -w(2) * w(0), 0.0, w(0) * ob, 0.0, -1.0, 0.0;
      rz.coef << -w(0) * w(1), w(0) * w(1), wd(2), -wrench(3), 0.0, 0.0, 0.0, -1.0;
      rx.rhs = wrench(1);
      ry.rhs = wrench(2);
      rz.rhs = 0.0;
      rx.axis = 0;
      ry.axis = 1;
      rz.axis = 2;
      rows.push_back(rx);
      rows.push_back(ry);
      rows.push_back(rz);
    }
    // Axis weights: 1 / RMS torque of that axis at the start values.
    Vec3<double> ms = Vec3<double>::Zero(), cnt = Vec3<double>::Zero();
    for (const auto& r : rows) {
      const double tq = r.axis == 2 ? r.coef(3) * q0(3) : r.rhs;
      ms(r.axis) += tq * tq;
      cnt(r.axis) += 1.0;
    }
    Vec3<double> wgt;
    for (int i = 0; i < 3; ++i) wgt(i) = 1.0 / std::sqrt(std::max(ms(i) / std::max(cnt(i), 1.0), 1e-300));
    // Solve for δ = (q − q0)/scale (minimum norm in directions the data do not fix).
    const long nq = long(q_free.size());
    Eigen::MatrixXd ata(nq, nq);
    Eigen::VectorXd atb(nq);
    std::vector<double> wr(rows.size(), 1.0);
    QVec q = q0;
    double sse = 0.0;
    for (int pass = 0; pass < 3; ++pass) {
      if (pass < 2) {
        ata.setZero();
        atb.setZero();
        Eigen::VectorXd x(nq);
        for (std::size_t r = 0; r < rows.size(); ++r) {
          const double wa = wgt(rows[r].axis);
          const double y = wa * (rows[r].rhs - rows[r].coef.dot(q0));
          for (long u = 0; u < nq; ++u) x(u) = wa * rows[r].coef(q_free[std::size_t(u)]) * qscale(q_free[std::size_t(u)]);
          ata.selfadjointView<Eigen::Lower>().rankUpdate(x, wr[r]);
          atb += wr[r] * x * y;
        }
        ata = ata.selfadjointView<Eigen::Lower>();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ata);
        const double lmax = eig.eigenvalues().maxCoeff();
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(nq);
        for (long i = 0; i < nq; ++i) {
          const double l = eig.eigenvalues()(i);
          if (l > 1e-10 * lmax) delta += eig.eigenvectors().col(i) * (eig.eigenvectors().col(i).dot(atb) / l);
        }
        q = q0;
        for (long u = 0; u < nq; ++u) q(q_free[std::size_t(u)]) += delta(u) * qscale(q_free[std::size_t(u)]);
      }
      std::vector<double> res(rows.size());
      for (std::size_t r = 0; r < rows.size(); ++r) res[r] = wgt(rows[r].axis) * (rows[r].rhs - rows[r].coef.dot(q));
      sse = detail::huber_reweight(res, &wr);
    }
    *q_out = q;
    return sse;
  };

  double delay = terms.delay;
  Vec3<double> c;
  double tm = search_tm(delay, 24, 30);
  if (delay_free) {
    // The delay by a grid on the torque fit (the thrust fit when no torque
    // parameter is free), T_m and the thrust curve refitted at each point.
    const FreeParameter* f = find_free(opt, IdentParam::delay);
    const double lo = std::max(f->lower, 0.0);
    const double hi = std::isfinite(f->upper) ? f->upper : lo + 0.1;
    const double step = std::max(median_step(log), (hi - lo) / 20.0);
    double best = std::numeric_limits<double>::infinity();
    for (double d = lo; d <= hi + 1e-12; d += step) {
      const double tmd = search_tm(d, 12, 16);
      const double e_thrust = fit_thrust(tmd, d, &c);
      double e = e_thrust;
      if (!rates.empty()) {
        QuadParams pd = p;
        set_thrust(&pd, tmd, c);
        QVec qd;
        e = fit_torque(pd, d, &qd);
      }
      if (e < best) { best = e; delay = d; tm = tmd; }
    }
    terms.delay = clamp_to(opt, IdentParam::delay, delay);
  }
  fit_thrust(tm, delay, &c);
  set_thrust(&p, tm, c);
  if (!q_free.empty()) {
    QVec q;
    fit_torque(p, delay, &q);
    for (int j : q_free) {
      double v = q(j);
      if (j < 4 && !(v > 0.0)) v = q0(j);  // an inertia or K_τ must stay positive
      if (j == 4 && v < 0.0) v = 0.0;
      if (j < 5) set_param(&p, &terms, qs[j], clamp_to(opt, qs[j], v));
      else set_param(&p, &terms, qs[j], clamp_to(opt, qs[j], v));
    }
  }
  if (terms_out) *terms_out = terms;
  return p;
}

double hover_command(const QuadParams& p) {
  const double c0 = p.actuator.c0, c1 = p.actuator.c1, c2 = p.actuator.c2;
  const double f = p.m * p.g / 4.0;
  double u;
  if (c2 != 0.0) {
    const double disc = c1 * c1 - 4.0 * c2 * (c0 - f);
    if (disc < 0.0) return kNaN;
    u = (std::sqrt(disc) - c1) / (2.0 * c2);
  } else {
    if (c1 == 0.0) return kNaN;
    u = (f - c0) / c1;
  }
  return u >= 0.0 && u <= 1.0 ? u : kNaN;
}

double thrust_curve_rms(const FlightLog& log, const std::vector<Segment>& segments, const QuadParams& p,
                        double gap_factor, double delay) {
  const auto a = lagged_commands(log, std::max(p.actuator.motor_lag, 1e-6), gap_factor * median_step(log), delay);
  double s2 = 0.0;
  long n = 0;
  for (const auto& seg : segments)
    for (std::size_t k = seg.begin; k < seg.end; ++k) {
      const double e = rotor_thrusts(p.actuator, a[k]).sum() / p.m - log.specific_force_z[k];
      s2 += e * e;
      ++n;
    }
  return n > 0 ? std::sqrt(s2 / double(n)) : kNaN;
}

std::pair<double, double> hover_command_range(const FlightLog& log, const std::vector<Segment>& segments, double g,
                                              double accel_tol, double rate_tol) {
  std::vector<double> u;
  for (const auto& seg : segments)
    for (std::size_t k = seg.begin; k < seg.end; ++k)
      if (std::abs(log.specific_force_z[k] - g) < accel_tol && log.gyro[k].norm() < rate_tol)
        u.push_back(log.command[k].mean());
  if (u.size() < 100) return {kNaN, kNaN};
  std::sort(u.begin(), u.end());
  return {u[u.size() * 5 / 100], u[u.size() * 95 / 100]};
}

void segment_residuals(const FlightLog& log, const Segment& segment, const IdentificationOptions& options,
                       const Vec4<double>& sigma, const std::vector<double>& x, std::vector<double>* residuals,
                       Eigen::MatrixXd* jacobian) {
  ModelContext ctx;
  ctx.log = &log;
  ctx.base = options.vehicle;
  ctx.base_terms = options.terms;
  ctx.delayed = options.terms.delay > 0.0;
  for (const auto& f : options.free) {
    if (f.id == IdentParam::delay) ctx.delayed = true;
    ctx.free.push_back(f.id);
    ctx.scale.push_back(1.0);
  }
  ctx.sigma = sigma;
  ctx.loss = options.loss;
  ctx.loss_scale = options.loss_scale;
  const SegmentCost cost(&ctx, segment);
  const std::size_t n = options.free.size();
  std::vector<const double*> params(1 + n);
  params[0] = x.data();
  for (std::size_t i = 0; i < n; ++i) params[1 + i] = &x[7 + i];
  residuals->assign(std::size_t(cost.num_residuals()), 0.0);
  if (!jacobian) {
    cost.Evaluate(params.data(), residuals->data(), nullptr);
    return;
  }
  const int rows = cost.num_residuals();
  std::vector<std::vector<double>> blocks(1 + n);
  std::vector<double*> jacs(1 + n);
  blocks[0].resize(std::size_t(rows) * 7);
  for (std::size_t i = 0; i < n; ++i) blocks[1 + i].resize(std::size_t(rows));
  for (std::size_t i = 0; i <= n; ++i) jacs[i] = blocks[i].data();
  cost.Evaluate(params.data(), residuals->data(), jacs.data());
  jacobian->resize(rows, long(7 + n));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 7; ++c) (*jacobian)(r, c) = blocks[0][std::size_t(r) * 7 + std::size_t(c)];
    for (std::size_t i = 0; i < n; ++i) (*jacobian)(r, long(7 + i)) = blocks[1 + i][std::size_t(r)];
  }
}

// ---------------------------------------------------------------- identify

std::string IdentificationSummary::BriefReport() const {
  std::ostringstream s;
  if (!ok) {
    s << "identification did not run: " << message;
    return s.str();
  }
  s << "identification " << (partial ? "interrupted (best iterate kept)" : termination) << ": " << iterations
    << " iterations, " << linear_solver << ", " << segments.size() << " segments, cost " << initial_cost << " -> "
    << final_cost << ", rms whitened residual " << rms_residual << ", " << seconds << " s (solver " << solver_seconds
    << " s of which Jacobians " << jacobian_seconds << " s, linear solver " << linear_solver_seconds
    << " s; covariance " << covariance_seconds << " s)\n";
  for (const auto& e : parameters) {
    s << "  " << e.name << " = " << e.value;
    if (e.identifiable && std::isfinite(e.std)) s << " +- " << e.std << " (95% CI [" << e.ci_low << ", " << e.ci_high << "])";
    if (!e.identifiable) s << " (not identifiable)";
    if (e.at_bound) s << " (at a bound)";
    s << "\n";
  }
  for (const auto& u : unidentifiable) {
    s << "  not separable: " << u.reason;
    if (!u.combination.empty()) s << "; identifiable combination " << u.combination << " = " << u.value << " +- " << u.std;
    s << "\n";
  }
  return s.str();
}

namespace {

/// Information matrix of the free parameters with the segment states
/// eliminated: the sum over segments of the Schur complement of JᵀJ (data
/// residuals only), from the same Jacobians Ceres uses, at the current values.
Eigen::MatrixXd reduced_information(SegmentCache* cache, const std::vector<std::unique_ptr<SegmentCost>>& evaluators,
                                    std::vector<std::array<double, 7>>* states, std::vector<double>* theta) {
  const std::size_t nfree = theta->size();
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(long(nfree), long(nfree));
  cache->PrepareForEvaluation(true, true);
  for (std::size_t s = 0; s < evaluators.size(); ++s) {
    const int rows = evaluators[s]->num_residuals();
    std::vector<double> res(static_cast<std::size_t>(rows));
    Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor> js(rows, 7);
    Eigen::MatrixXd jp(rows, long(nfree));
    std::vector<std::vector<double>> jcols(nfree, std::vector<double>(std::size_t(rows)));
    std::vector<const double*> params(1 + nfree);
    std::vector<double*> jacs(1 + nfree);
    params[0] = (*states)[s].data();
    jacs[0] = js.data();
    for (std::size_t i = 0; i < nfree; ++i) { params[1 + i] = &(*theta)[i]; jacs[1 + i] = jcols[i].data(); }
    if (!cache->lookup(s, params.data(), res.data(), jacs.data()))
      evaluators[s]->Evaluate(params.data(), res.data(), jacs.data());
    for (std::size_t i = 0; i < nfree; ++i)
      for (int r = 0; r < rows; ++r) jp(r, long(i)) = jcols[i][std::size_t(r)];
    const Eigen::Matrix<double, 7, 7> hss = js.transpose() * js;
    const Eigen::Matrix<double, 7, Eigen::Dynamic> hsp = js.transpose() * jp;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 7, 7>> eig(hss);
    const double lmax = std::max(eig.eigenvalues().maxCoeff(), 1e-300);
    Eigen::Matrix<double, 7, 7> hss_pinv = Eigen::Matrix<double, 7, 7>::Zero();
    for (int i = 0; i < 7; ++i)
      if (eig.eigenvalues()(i) > 1e-14 * lmax)
        hss_pinv += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / eig.eigenvalues()(i);
    info += jp.transpose() * jp - hsp.transpose() * hss_pinv * hsp;
  }
  return 0.5 * (info + info.transpose());
}

/// What the information matrix says about the parameters `considered`.
struct Identifiability {
  std::vector<bool> identifiable;       ///< per free parameter (false for those not considered)
  std::vector<Unidentifiable> groups;   ///< not informed (one name) or not separable (several)
  std::vector<long> rest;               ///< the considered parameters informed on their own
  Eigen::MatrixXd c_pinv;               ///< pseudo-inverse of the unit-diagonal information of `rest`
  Eigen::VectorXd dinv;                 ///< 1/√diag(information) over `rest`
};

/// A parameter is not informed when its conditional relative standard error
/// (all others known) exceeds opt.max_relative_std. A direction v of the
/// unit-diagonal information c = D^{-1/2} I D^{-1/2} (eigenvalue l) is not
/// separable when l < opt.rank_tolerance or when one standard error along it,
/// δθ_a = σ v_a/√(l I_aa), moves some parameter by more than max_relative_std
/// of its value: the data cannot tell the parameters apart along v.
Identifiability analyse_identifiability(const Eigen::MatrixXd& info, const std::vector<long>& considered,
                                        const std::vector<double>& theta, const std::vector<std::string>& names,
                                        double variance, const IdentificationOptions& opt) {
  Identifiability out;
  out.identifiable.assign(theta.size(), false);
  // Relative to the value, or for a parameter whose bounds admit zero (a
  // bias, a delay, a polynomial coefficient) to the larger of the value and
  // its scale (θ = 1).
  const auto reference = [&](long i) {
    const double v = std::abs(theta[std::size_t(i)]);
    return opt.free[std::size_t(i)].lower > 0.0 ? std::max(v, 1e-300) : std::max(v, 1.0);
  };
  const double sigma = std::sqrt(std::max(variance, 0.0));
  for (long i : considered) {
    const double ii = info(i, i);
    const double rel = ii > 0.0 ? sigma / std::sqrt(ii) / reference(i)
                                : std::numeric_limits<double>::infinity();
    if (rel < opt.max_relative_std) {
      out.rest.push_back(i);
      out.identifiable[std::size_t(i)] = true;
      continue;
    }
    Unidentifiable u;
    u.names = {names[std::size_t(i)]};
    u.null_direction = {1.0};
    u.reason = names[std::size_t(i)] + " is not informed by the data (conditional relative standard error " +
               (std::isfinite(rel) ? std::to_string(rel) : std::string("infinite")) + ")";
    out.groups.push_back(u);
  }
  const long nr = long(out.rest.size());
  Eigen::MatrixXd c(nr, nr);
  out.dinv.resize(nr);
  for (long a = 0; a < nr; ++a) out.dinv(a) = 1.0 / std::sqrt(info(out.rest[a], out.rest[a]));
  for (long a = 0; a < nr; ++a)
    for (long b = 0; b < nr; ++b) c(a, b) = info(out.rest[a], out.rest[b]) * out.dinv(a) * out.dinv(b);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  out.c_pinv = Eigen::MatrixXd::Zero(nr, nr);
  for (long k = 0; k < nr; ++k) {
    const double l = eig.eigenvalues()(k);
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    // Relative change of each parameter at one standard error along v.
    Eigen::VectorXd rel(nr);
    for (long a = 0; a < nr; ++a)
      rel(a) = sigma * v(a) * out.dinv(a) / reference(out.rest[a]);
    const double move = l > 0.0 ? rel.cwiseAbs().maxCoeff() / std::sqrt(l) : std::numeric_limits<double>::infinity();
    if (l >= opt.rank_tolerance && move <= opt.max_relative_std) {
      out.c_pinv += v * v.transpose() / l;
      continue;
    }
    // Null direction in log-parameters: δ log p_a ∝ rel_a (sign of θ_a kept).
    Unidentifiable u;
    Eigen::VectorXd dlog(nr);
    for (long a = 0; a < nr; ++a) dlog(a) = rel(a) * (theta[std::size_t(out.rest[a])] < 0 ? -1.0 : 1.0);
    if (dlog.norm() > 0.0) dlog.normalize();
    const double vmax = dlog.cwiseAbs().maxCoeff();
    for (long a = 0; a < nr; ++a) {
      if (!(std::abs(dlog(a)) > 0.05 * vmax)) continue;
      u.names.push_back(names[std::size_t(out.rest[a])]);
      u.null_direction.push_back(dlog(a));
      out.identifiable[std::size_t(out.rest[a])] = false;
    }
    std::string list;
    for (std::size_t i = 0; i < u.names.size(); ++i)
      list += (i == 0 ? "" : (i + 1 == u.names.size() ? " and " : ", ")) + u.names[i];
    std::ostringstream why_not;
    why_not << list << " cannot be separated by these data (normalised information eigenvalue " << l;
    if (std::isfinite(move)) why_not << "; one standard error along this direction changes them by up to " << 100.0 * move << " %";
    why_not << ")";
    u.reason = why_not.str();
    out.groups.push_back(u);
  }
  return out;
}

/// The identifiable combination of a non-separable pair, p_a · p_b^e with
/// e = −u_a/u_b (rounded to ±1 when within 0.05), so that it does not change
/// along the null direction u; sets u->combination and returns e.
double name_combination(Unidentifiable* u) {
  double e = -u->null_direction[0] / u->null_direction[1];
  if (std::abs(e + 1.0) < 0.05) {
    u->combination = u->names[0] + "/" + u->names[1];
    return -1.0;
  }
  if (std::abs(e - 1.0) < 0.05) {
    u->combination = u->names[0] + "*" + u->names[1];
    return 1.0;
  }
  std::ostringstream o;
  o << u->names[0] << "*" << u->names[1] << "^" << e;
  u->combination = o.str();
  return e;
}

}  // namespace

IdentificationSummary identify(const FlightLog& log, const IdentificationOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  IdentificationSummary sum;
  std::string why;
  if (!log.is_valid(&why)) { sum.message = "invalid log: " + why; return sum; }
  if (!opt.IsValid(&why)) { sum.message = "invalid options: " + why; return sum; }
  sum.median_step = median_step(log);
  sum.segments = cut_segments(log, opt);
  if (sum.segments.empty()) {
    sum.message = "no usable data: the windows hold no run of at least " + std::to_string(opt.min_segment_samples) +
                  " samples with motors on";
    return sum;
  }
  const std::size_t nfree = opt.free.size();

  // Noise levels for whitening (SPEC-free choice: robust second differences).
  ModelContext ctx;
  ctx.log = &log;
  for (int sig = 0; sig < 4; ++sig) {
    if (!std::isnan(opt.noise_sigma(sig))) { ctx.sigma(sig) = opt.noise_sigma(sig); continue; }
    std::vector<std::vector<double>> pieces;
    double ms = 0.0;
    long n = 0;
    for (const auto& s : sum.segments) {
      std::vector<double> x;
      for (std::size_t k = s.begin; k < s.end; ++k) {
        const double v = sig < 3 ? log.gyro[k](sig) : log.specific_force_z[k];
        x.push_back(v);
        ms += v * v;
        ++n;
      }
      pieces.push_back(std::move(x));
    }
    const double floor = 1e-9 * std::sqrt(ms / double(std::max(n, 1L))) + 1e-12;
    ctx.sigma(sig) = std::max(estimate_noise_sigma(pieces), floor);
  }
  ctx.loss = opt.loss;
  ctx.loss_scale = opt.loss_scale;

  // Start values: the case's, then the equation-error estimate.
  const QuadParams p_start = start_vehicle(opt);
  const ModelTerms terms_start = start_terms(opt);
  ModelTerms terms_init = terms_start;
  const QuadParams p_init =
      opt.equation_error_guess ? equation_error_estimate(log, sum.segments, opt, &terms_init) : p_start;
  ctx.base = p_init;
  ctx.base_terms = terms_init;
  ctx.delayed = terms_init.delay > 0.0 || is_free(opt, IdentParam::delay);
  std::vector<double> theta(nfree);
  for (std::size_t i = 0; i < nfree; ++i) {
    ctx.free.push_back(opt.free[i].id);
    ctx.scale.push_back(scale_for(opt.free[i], get_param(p_start, terms_start, opt.free[i].id), p_start));
    theta[i] = get_param(p_init, terms_init, opt.free[i].id) / ctx.scale[i];
  }

  // Segment states: measured rates and the lagged command at each segment's start.
  const auto a0 = lagged_commands(log, p_init.actuator.motor_lag, opt.gap_factor * sum.median_step, terms_init.delay);
  std::vector<std::array<double, 7>> states(sum.segments.size());
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    const std::size_t k = sum.segments[s].begin;
    for (int i = 0; i < 3; ++i) states[s][i] = log.gyro[k](i);
    for (int i = 0; i < 4; ++i) states[s][3 + i] = std::clamp(a0[k](i), 0.0, 1.0);
  }
  const auto states_start = states;
  const std::vector<double> theta_start = theta;

  std::vector<std::unique_ptr<SegmentCost>> evaluators;
  std::vector<const SegmentCost*> costs;
  std::vector<std::vector<const double*>> cost_params;
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    evaluators.push_back(std::make_unique<SegmentCost>(&ctx, sum.segments[s]));
    costs.push_back(evaluators.back().get());
    cost_params.push_back({states[s].data()});
    for (std::size_t i = 0; i < nfree; ++i) cost_params.back().push_back(&theta[i]);
  }
  SegmentCache cache(costs, cost_params, opt.num_threads);
  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.evaluation_callback = &cache;
  ceres::Problem problem(popt);
  std::vector<double*> blocks(1 + nfree);
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    blocks[0] = states[s].data();
    for (std::size_t i = 0; i < nfree; ++i) blocks[1 + i] = &theta[i];
    problem.AddResidualBlock(new CachedSegmentCost(&cache, s, evaluators[s].get()), nullptr, blocks);
    for (int i = 3; i < 7; ++i) {
      problem.SetParameterLowerBound(states[s].data(), i, 0.0);
      problem.SetParameterUpperBound(states[s].data(), i, 1.0);
    }
    sum.residuals += long(4 * (sum.segments[s].end - sum.segments[s].begin));
  }
  for (std::size_t i = 0; i < nfree; ++i) {
    const FreeParameter& f = opt.free[i];
    const double lower = f.id == IdentParam::delay ? std::max(f.lower, 0.0) : f.lower;
    if (std::isfinite(lower)) problem.SetParameterLowerBound(&theta[i], 0, lower / ctx.scale[i]);
    if (std::isfinite(f.upper)) problem.SetParameterUpperBound(&theta[i], 0, f.upper / ctx.scale[i]);
    if (f.prior_std > 0.0) problem.AddResidualBlock(new PriorCost(ctx.scale[i], f.prior_mean, f.prior_std), nullptr, &theta[i]);
  }

  ceres::Solver::Options sopt;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  sopt.linear_solver_type = opt.linear_solver == LinearSolver::sparse_schur && nfree > 0 ? ceres::SPARSE_SCHUR
                                                                                         : ceres::SPARSE_NORMAL_CHOLESKY;
  if (sopt.linear_solver_type == ceres::SPARSE_SCHUR) {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& st : states) ordering->AddElementToGroup(st.data(), 0);
    for (auto& th : theta) ordering->AddElementToGroup(&th, 1);
    sopt.linear_solver_ordering = ordering;
  }
  sopt.max_num_iterations = opt.max_iterations;
  sopt.use_nonmonotonic_steps = opt.nonmonotonic_steps;
  sopt.function_tolerance = opt.function_tolerance;
  sopt.parameter_tolerance = opt.parameter_tolerance;
  sopt.gradient_tolerance = opt.gradient_tolerance;
  sopt.num_threads = 1;  // the segments are evaluated on opt.num_threads threads by `cache`
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  ProgressCallback progress(opt.progress, opt.interrupt, &sum.partial);
  sopt.callbacks.push_back(&progress);

  // Identifiability at the start, at the noise level (whitened residual
  // variance 1): a parameter the data do not inform is held at its start
  // value, and of a set they cannot separate only the first (in the case's
  // order) stays free, so the fit does not wander along directions the data
  // do not see (on noisy data it would otherwise fit the noise there).
  std::vector<bool> held(nfree, false);
  std::vector<Unidentifiable> held_groups;
  std::vector<std::string> free_names;
  for (const auto& f : opt.free) free_names.push_back(std::string(param_name(f.id)));
  const auto free_index = [&](const std::string& name) {
    return std::size_t(std::find(free_names.begin(), free_names.end(), name) - free_names.begin());
  };
  const auto not_held = [&] {
    std::vector<long> v;
    for (std::size_t i = 0; i < nfree; ++i)
      if (!held[i]) v.push_back(long(i));
    return v;
  };
  // Holds the members of `groups` (all but the first of a set) at their start values.
  const auto hold = [&](std::vector<Unidentifiable> groups, const std::string& when) {
    for (auto& u : groups) {
      for (std::size_t m = u.names.size() == 1 ? 0 : 1; m < u.names.size(); ++m) {
        const std::size_t i = free_index(u.names[m]);
        held[i] = true;
        theta[i] = theta_start[i];
        problem.SetParameterBlockConstant(&theta[i]);
      }
      u.reason += "; found " + when + ": " +
                  (u.names.size() == 1 ? "held at its start value" : "all but " + u.names[0] + " held at their start values");
      if (opt.progress) std::fprintf(stderr, "identify: %s\n", u.reason.c_str());
      held_groups.push_back(u);
    }
  };
  if (nfree > 0 && opt.max_iterations > 0) {
    const Eigen::MatrixXd info0 = reduced_information(&cache, evaluators, &states, &theta);
    hold(analyse_identifiability(info0, not_held(), theta, free_names, 1.0, opt).groups, "at the start");
  }
  ceres::Solver::Summary cs;
  double first_stage_initial_cost = -1.0;
  sum.noise_method = "robust second differences of each signal (sensor noise)";
  for (int sig = 0; sig < 4; ++sig)
    if (!std::isnan(opt.noise_sigma(sig))) sum.noise_method = "given in the options";
  if (opt.noise_from_residuals && opt.max_iterations > 0) {
    // First solve with the sensor-noise levels, then whiten by the spread of
    // the residuals of that fit (1.4826·MAD per signal) and solve again.
    ceres::Solver::Options first = sopt;
    first.max_num_iterations = std::min(opt.first_stage_iterations, opt.max_iterations);
    ceres::Solver::Summary cs1;
    ceres::Solve(first, &problem, &cs1);
    sum.first_stage_iterations = int(cs1.iterations.size()) - 1;
    first_stage_initial_cost = cs1.initial_cost;
    std::vector<std::vector<double>> res(4);
    for (std::size_t s = 0; s < sum.segments.size(); ++s) {
      std::vector<Vec4<double>> pred;
      evaluators[s]->predict(states[s].data(), theta, &pred);
      for (std::size_t k = sum.segments[s].begin; k < sum.segments[s].end; ++k) {
        const Vec4<double>& y = pred[k - sum.segments[s].begin];
        for (int a = 0; a < 3; ++a) res[std::size_t(a)].push_back(y(a) - log.gyro[k](a));
        res[3].push_back(y(3) - log.specific_force_z[k]);
      }
    }
    for (int sig = 0; sig < 4; ++sig) {
      auto& r = res[std::size_t(sig)];
      if (!std::isnan(opt.noise_sigma(sig)) || r.empty()) continue;
      ctx.sigma(sig) = std::max(detail::normal_mad(&r), ctx.sigma(sig));
    }
    cache.invalidate();
    sum.noise_method = "1.4826 MAD of the residuals after a first solve of " +
                       std::to_string(sum.first_stage_iterations) + " iterations (model error included)";
    sopt.max_num_iterations = std::max(opt.max_iterations - sum.first_stage_iterations, 0);
    if (sum.partial) sopt.max_num_iterations = 0;
  }
  ceres::Solve(sopt, &problem, &cs);
  int resolve_iterations = 0;
  std::optional<Eigen::MatrixXd> final_info;  // at the solution, when no second solve moved it
  if (nfree > 0 && !sum.partial && opt.max_iterations > 0 && cs.num_successful_steps > 0) {
    // Sets the fit shows the data cannot separate (on noisy data the start
    // point can hide them): hold them as above and solve again, so that the
    // held values are the start values, not wherever the fit wandered.
    const std::vector<long> considered = not_held();
    const long unknowns = long(considered.size()) + 7L * long(sum.segments.size());
    const double variance = 2.0 * cs.final_cost / double(std::max(sum.residuals - unknowns, 1L));
    final_info = reduced_information(&cache, evaluators, &states, &theta);
    auto found = analyse_identifiability(*final_info, considered, theta, free_names, variance, opt).groups;
    if (!found.empty()) {
      final_info.reset();
      hold(found, "after the fit");
      resolve_iterations = int(cs.iterations.size()) - 1;
      ceres::Solver::Options again = sopt;
      again.max_num_iterations = std::max(sopt.max_num_iterations - resolve_iterations, 1);
      ceres::Solver::Summary cs2;
      ceres::Solve(again, &problem, &cs2);
      cs2.initial_cost = cs.initial_cost;
      cs = cs2;
    }
  }

  sum.ok = cs.termination_type != ceres::FAILURE || cs.num_successful_steps > 0;
  sum.converged = cs.termination_type == ceres::CONVERGENCE;
  sum.termination = ceres::TerminationTypeToString(cs.termination_type);
  sum.message = cs.message;
  sum.linear_solver = std::string(ceres::LinearSolverTypeToString(cs.linear_solver_type_used)) + " (" +
                      ceres::SparseLinearAlgebraLibraryTypeToString(cs.sparse_linear_algebra_library_type) + ")";
  sum.iterations = int(cs.iterations.size()) - 1 + sum.first_stage_iterations + resolve_iterations;
  sum.initial_cost = first_stage_initial_cost >= 0.0 ? first_stage_initial_cost : cs.initial_cost;
  sum.solver_seconds = cs.total_time_in_seconds;
  sum.jacobian_seconds = cs.jacobian_evaluation_time_in_seconds + cs.residual_evaluation_time_in_seconds;
  sum.linear_solver_seconds = cs.linear_solver_time_in_seconds;
  sum.final_cost = cs.final_cost;
  const long unknowns = long(nfree) + 7L * long(sum.segments.size());
  sum.dof = std::max(sum.residuals - unknowns, 1L);
  sum.residual_variance = 2.0 * cs.final_cost / double(sum.dof);
  sum.rms_residual = std::sqrt(2.0 * cs.final_cost / double(std::max(sum.residuals, 1L)));

  QuadParams fitted = p_init;
  ModelTerms fitted_terms = terms_init;
  for (std::size_t i = 0; i < nfree; ++i) set_param(&fitted, &fitted_terms, opt.free[i].id, theta[i] * ctx.scale[i]);
  sum.fitted = fitted;
  sum.fitted_terms = fitted_terms;

  // Per-sample predictions and residual statistics per signal.
  std::vector<Vec4<double>> pred_start;
  for (std::size_t s = 0; s < sum.segments.size(); ++s) {
    evaluators[s]->predict(states[s].data(), theta, &sum.predicted);
    evaluators[s]->predict(states_start[s].data(), theta_start, &pred_start);
    for (std::size_t k = sum.segments[s].begin; k < sum.segments[s].end; ++k) {
      sum.t.push_back(log.t[k]);
      sum.window_of_sample.push_back(sum.segments[s].window);
      sum.measured.emplace_back(log.gyro[k](0), log.gyro[k](1), log.gyro[k](2), log.specific_force_z[k]);
    }
  }
  for (int sig = 0; sig < 4; ++sig) {
    SignalStats st;
    st.name = kSignalNames[sig];
    st.unit = kSignalUnits[sig];
    st.sigma = ctx.sigma(sig);
    double s2 = 0.0, s2i = 0.0, s1 = 0.0;
    for (std::size_t k = 0; k < sum.t.size(); ++k) {
      const double e = sum.predicted[k](sig) - sum.measured[k](sig);
      const double ei = pred_start[k](sig) - sum.measured[k](sig);
      s2 += e * e;
      s2i += ei * ei;
      s1 += e;
    }
    st.samples = long(sum.t.size());
    st.rms = std::sqrt(s2 / double(st.samples));
    st.rms_initial = std::sqrt(s2i / double(st.samples));
    st.mean = s1 / double(st.samples);
    sum.signals.push_back(st);
  }

  // Estimates (identifiability and standard errors below).
  for (std::size_t i = 0; i < nfree; ++i) {
    ParameterEstimate e;
    e.id = opt.free[i].id;
    e.name = std::string(param_name(e.id));
    e.initial = get_param(p_start, terms_start, e.id);
    e.equation_error = get_param(p_init, terms_init, e.id);
    e.value = theta[i] * ctx.scale[i];
    const double tol = 1e-6 * ctx.scale[i];
    e.at_bound = (std::isfinite(opt.free[i].lower) && e.value - opt.free[i].lower < tol) ||
                 (std::isfinite(opt.free[i].upper) && opt.free[i].upper - e.value < tol);
    sum.parameters.push_back(e);
  }

  const auto cov_start = std::chrono::steady_clock::now();
  if (nfree > 0 && sum.ok) {
    const Eigen::MatrixXd info = final_info ? *final_info : reduced_information(&cache, evaluators, &states, &theta);
    Identifiability post = analyse_identifiability(info, not_held(), theta, free_names, sum.residual_variance, opt);
    // The sets found at the start (their other members held there) come first.
    std::vector<bool> identifiable = post.identifiable;
    for (const auto& u : held_groups)
      for (const auto& n : u.names) identifiable[free_index(n)] = false;
    for (auto& u : post.groups)
      if (u.names.size() == 2) {
        // Var(log combination) = gᵀ S⁺ g with g = (1/θ_a, e/θ_b) in θ coordinates.
        const double e = name_combination(&u);
        const long nr = long(post.rest.size());
        long ia = -1, ib = -1;
        for (long a = 0; a < nr; ++a) {
          if (free_names[std::size_t(post.rest[a])] == u.names[0]) ia = a;
          if (free_names[std::size_t(post.rest[a])] == u.names[1]) ib = a;
        }
        if (ia < 0 || ib < 0) continue;
        const double va = sum.parameters[std::size_t(post.rest[ia])].value;
        const double vb = sum.parameters[std::size_t(post.rest[ib])].value;
        u.value = va * std::pow(vb, e);
        Eigen::VectorXd g = Eigen::VectorXd::Zero(nr);
        g(ia) = 1.0 / theta[std::size_t(post.rest[ia])] * post.dinv(ia);
        g(ib) = e / theta[std::size_t(post.rest[ib])] * post.dinv(ib);
        const double var_log = sum.residual_variance * g.dot(post.c_pinv * g);
        u.std = std::abs(u.value) * std::sqrt(std::max(var_log, 0.0));
      }
    sum.unidentifiable = held_groups;
    sum.unidentifiable.insert(sum.unidentifiable.end(), post.groups.begin(), post.groups.end());

    // Standard errors: ceres::Covariance (SuiteSparse QR) with the
    // non-identifiable parameters held, scaled by the residual variance. The
    // free member of a set held at the start is included: its standard error
    // (the others known) is that of the set's combination.
    std::vector<bool> in_covariance = post.identifiable;
    std::vector<const double*> cov_blocks;
    for (std::size_t i = 0; i < nfree; ++i) {
      if (in_covariance[i]) cov_blocks.push_back(&theta[i]);
      else if (!held[i]) problem.SetParameterBlockConstant(&theta[i]);
    }
    std::vector<double> var_theta(nfree, kNaN);
    if (!cov_blocks.empty()) {
      ceres::Covariance::Options copt;
      copt.algorithm_type = ceres::SPARSE_QR;
      copt.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
      copt.num_threads = opt.num_threads;
      ceres::Covariance cov(copt);
      std::vector<std::pair<const double*, const double*>> pairs;
      for (const double* b : cov_blocks) pairs.emplace_back(b, b);
      if (cov.Compute(pairs, &problem)) {
        sum.covariance_ok = true;
        sum.covariance_message = "ceres::Covariance, SPARSE_QR (SuiteSparse), scaled by the residual variance";
        for (std::size_t i = 0; i < nfree; ++i) {
          if (!in_covariance[i]) continue;
          double v = 0.0;
          cov.GetCovarianceBlock(&theta[i], &theta[i], &v);
          var_theta[i] = v * sum.residual_variance;
        }
      } else {
        // Fall back to the Schur-complement information (the same quantity by a second route).
        sum.covariance_message =
            "ceres::Covariance failed (Jacobian numerically rank deficient); standard errors from the "
            "pseudo-inverse of the reduced information matrix";
        const long nr = long(post.rest.size());
        for (long a = 0; a < nr; ++a) {
          const std::size_t i = std::size_t(post.rest[a]);
          if (in_covariance[i]) var_theta[i] = post.c_pinv(a, a) * post.dinv(a) * post.dinv(a) * sum.residual_variance;
        }
      }
    }
    for (std::size_t i = 0; i < nfree; ++i) {
      auto& e = sum.parameters[i];
      e.held = held[i];
      e.identifiable = identifiable[i];
      if (!in_covariance[i] || !std::isfinite(var_theta[i])) continue;
      const double sd = std::sqrt(std::max(var_theta[i], 0.0)) * ctx.scale[i];
      if (!identifiable[i]) {
        // The free member of a set held at the start: the combination's error.
        for (std::size_t g = 0; g < held_groups.size(); ++g) {
          auto& u = sum.unidentifiable[g];
          if (u.names.size() != 2 || u.names[0] != e.name) continue;
          const double ex = name_combination(&u);
          u.value = e.value * std::pow(sum.parameters[free_index(u.names[1])].value, ex);
          u.std = std::abs(u.value) * sd / std::max(std::abs(e.value), 1e-300);
        }
        continue;
      }
      e.std = sd;
      e.ci_low = e.value - 1.959963984540054 * e.std;
      e.ci_high = e.value + 1.959963984540054 * e.std;
    }
  }
  sum.covariance_seconds = seconds_since(cov_start);
  sum.seconds = seconds_since(start);
  return sum;
}

}  // namespace qcd::design
