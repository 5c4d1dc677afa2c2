// The output-error cost of one shooting segment: the rotational model
// integrated over the logged steps, whitened and robustified residuals, and
// their Jacobians by Jets (the one file that instantiates them, flattened).
#include <cmath>

#include "core/integrate.hpp"
#include "core/rigid_body_model.hpp"
#include "core/rotors.hpp"
#include "design/flatten.hpp"
#include "design/identify/internal.hpp"

namespace qcd::design {

namespace identify_detail {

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
    const Vec4<T> f = rotor_thrusts(p.actuator, a) * terms.thrust_scale;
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

}  // namespace

bool SegmentCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  if (!jacobians) return evaluate<double, 0>(parameters, residuals, nullptr);
  // Three Jet widths (segment state + up to 4, 8 or 10 parameters) keep
  // the compile cost of this file low; unused derivative lanes stay zero.
  const std::size_t n = ctx_->free.size();
  if (n <= 4) return evaluate<ceres::Jet<double, 11>, 11>(parameters, residuals, jacobians);
  if (n <= 8) return evaluate<ceres::Jet<double, 15>, 15>(parameters, residuals, jacobians);
  if (n <= 11) return evaluate<ceres::Jet<double, 18>, 18>(parameters, residuals, jacobians);
  if (n <= std::size_t(kMaxIdentifiedParameters)) return evaluate<ceres::Jet<double, 21>, 21>(parameters, residuals, jacobians);
  return false;
}

/// Predicted gyro and specific force at every sample (double), for statistics and plots.
void SegmentCost::predict(const double* state, const std::vector<double>& theta, std::vector<Vec4<double>>* out) const {
  QuadParams p = ctx_->base;
  ModelTerms terms = ctx_->base_terms;
  for (std::size_t i = 0; i < ctx_->free.size(); ++i)
    set_param(&p, &terms, ctx_->free[i], theta[ctx_->global[i]] * ctx_->scale[i]);
  RateState<double> x0;
  for (int i = 0; i < 7; ++i) x0(i) = state[i];
  simulate_segment(p, terms, ctx_->delayed, *ctx_->log, seg_, x0, [&](std::size_t, const RateState<double>& x, double sf) {
    out->emplace_back(x(0), x(1), x(2), sf);
  });
}

template <class T, int N>
bool SegmentCost::evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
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

}  // namespace identify_detail

using namespace identify_detail;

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
    ctx.global.push_back(ctx.free.size());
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

}  // namespace qcd::design
