// The equation-error start of an identification: the thrust curve and motor
// lag from the accelerometer, the inertias, yaw constant and torque biases
// from the differentiated gyro, each a linear fit with Huber reweighting.
#include <algorithm>
#include <cmath>

#include "design/identify/internal.hpp"
#include "design/robust_stats.hpp"

namespace qcd::design {

using namespace identify_detail;

namespace {

constexpr int kQ = 8;  // q = (Jxx, Jyy, Jzz, K_τ, Jr, τ_bx, τ_by, τ_bz), the torque fit's unknowns
using QVec = Eigen::Matrix<double, kQ, 1>;
constexpr IdentParam kThrustParams[3] = {IdentParam::c0, IdentParam::c1, IdentParam::c2};
constexpr IdentParam kTorqueParams[kQ] = {IdentParam::Jxx,    IdentParam::Jyy,    IdentParam::Jzz,
                                          IdentParam::K_tau,  IdentParam::Jr,     IdentParam::tau_bx,
                                          IdentParam::tau_by, IdentParam::tau_bz};
/// The largest motor lag the T_m search tries (s).
constexpr double kLagSearchMax = 0.5;
/// How far before the first segment the delayed commands are computed (s):
/// the lag is started 10 T_m + 0.1 s before the data (lag_for), T_m up to
/// kLagSearchMax, and the delay grid's default span is 0.1 s.
constexpr double kCommandWarmup = 5.2;

/// Golden-section search for the minimum of f over [a, b] (`iterations`
/// steps); returns the final bracket.
template <class F>
std::pair<double, double> golden_section(F&& f, double a, double b, int iterations) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < iterations; ++it) {
    if (f1 < f2) { b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = f(x1); }
    else { a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = f(x2); }
  }
  return {a, b};
}

/// The equation-error start (SPEC §2's rotational model read as equations
/// linear in the parameters):
///  1. thrust: m·a_z = Σ_i (c0 + c1 a_i + c2 a_i²), a the delayed, lagged
///     command; T_m by a log grid and a golden-section refinement;
///  2. torques: J ω̇ + ω × Jω − Jr ω × (0, 0, Ω̄) − τ_b = τ, linear in q,
///     ω and ω̇ from a local regression of the gyro;
///  3. the delay by a grid on the torque fit (the thrust fit when no torque
///     parameter is free), T_m and the thrust curve refitted at each point.
class EquationErrorStart {
 public:
  EquationErrorStart(const FlightLog& log, const std::vector<Segment>& segments, const IdentificationOptions& opt)
      : log_(log), segments_(segments), opt_(opt), p_(start_vehicle(opt)), terms_(start_terms(opt)) {}

  QuadParams run(ModelTerms* terms_out);

 private:
  void prepare();
  std::size_t index_before(double t) const {
    return std::size_t(std::lower_bound(log_.t.begin(), log_.t.end(), t) - log_.t.begin());
  }
  /// The delayed commands of the last delay asked for (the searches refit
  /// T_m many times per delay).
  const std::vector<Vec4<double>>& commands_for(double delay);
  std::vector<Vec4<double>> lag_for(double tm, double delay);
  /// The thrust curve at (T_m, delay): its robust sum of squares, *c_out.
  double fit_thrust(double tm, double delay, Vec3<double>* c_out);
  /// T_m minimising the thrust fit at `delay`.
  double search_time_constant(double delay, int n_grid, int n_golden);
  void set_thrust(QuadParams* q, double tm, const Vec3<double>& c) const;
  /// The smoothed rates and their local-regression derivatives (independent of the parameters).
  void differentiate_rates();
  /// The torque parameters at the vehicle pt: their robust weighted sum of squares, *q_out.
  double fit_torque(const QuadParams& pt, double delay, QVec* q_out);
  /// The delay (and T_m at it) minimising the torque or thrust fit.
  void search_delay(double* delay, double* tm);

  const FlightLog& log_;
  const std::vector<Segment>& segments_;
  const IdentificationOptions& opt_;
  QuadParams p_;
  ModelTerms terms_;
  double gap_ = 0.0;
  bool tm_free_ = false, delay_free_ = false;
  std::vector<int> c_free_, q_free_;
  std::size_t data_hi_ = 0, u_lo_ = 0;
  double t_first_ = 0.0;
  double cached_delay_ = 0.0;
  std::vector<Vec4<double>> cached_u_;
  std::vector<RateSample> rates_;
  QVec q0_, qscale_;
};

void EquationErrorStart::prepare() {
  gap_ = opt_.gap_factor * median_step(log_);
  tm_free_ = is_free(opt_, IdentParam::T_m);
  delay_free_ = is_free(opt_, IdentParam::delay);
  for (int j = 0; j < 3; ++j)
    if (is_free(opt_, kThrustParams[j])) c_free_.push_back(j);
  // Only the samples of the segments and a warm-up before them (e^-10 of the
  // lag's start value left) are computed.
  for (const auto& s : segments_) data_hi_ = std::max(data_hi_, s.end);
  t_first_ = log_.t[segments_.front().begin];
  u_lo_ = index_before(t_first_ - kCommandWarmup);
  cached_delay_ = terms_.delay;
  cached_u_ = delayed_commands(log_, cached_delay_, u_lo_, data_hi_);
  for (int j = 0; j < kQ; ++j)
    if (is_free(opt_, kTorqueParams[j])) q_free_.push_back(j);
  if (!q_free_.empty()) differentiate_rates();
  q0_ << p_.Jxx, p_.Jyy, p_.Jzz, p_.layout.yaw_per_thrust, p_.Jr, terms_.torque_bias(0), terms_.torque_bias(1),
      terms_.torque_bias(2);
  for (int j = 0; j < kQ; ++j) {
    const FreeParameter* f = find_free(opt_, kTorqueParams[j]);
    qscale_(j) = std::abs(q0_(j)) > 0 ? std::abs(q0_(j)) : (f ? scale_for(*f, 0.0, p_) : 1e-8);
  }
}

const std::vector<Vec4<double>>& EquationErrorStart::commands_for(double delay) {
  if (delay != cached_delay_) {
    cached_delay_ = delay;
    cached_u_ = delayed_commands(log_, delay, u_lo_, data_hi_);
  }
  return cached_u_;
}

std::vector<Vec4<double>> EquationErrorStart::lag_for(double tm, double delay) {
  return lagged_commands(log_, commands_for(delay), tm, gap_, index_before(t_first_ - 10.0 * tm - 0.1), data_hi_);
}

double EquationErrorStart::fit_thrust(double tm, double delay, Vec3<double>* c_out) {
  const auto a = lag_for(tm, delay);
  Vec3<double> c(p_.actuator.c0, p_.actuator.c1, p_.actuator.c2);
  std::vector<std::array<double, 4>> rows;  // basis 4, Σa, Σa², target
  for (const auto& s : segments_)
    for (std::size_t k = s.begin; k < s.end; ++k)
      rows.push_back({4.0, a[k].sum(), a[k].squaredNorm(), p_.m * log_.specific_force_z[k]});
  std::vector<double> w(rows.size(), 1.0);
  double sse = 0.0;
  for (int pass = 0; pass < 2; ++pass) {
    if (!c_free_.empty()) {
      Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(long(c_free_.size()), long(c_free_.size()));
      Eigen::VectorXd atb = Eigen::VectorXd::Zero(long(c_free_.size()));
      for (std::size_t r = 0; r < rows.size(); ++r) {
        double y = rows[r][3];
        for (int j = 0; j < 3; ++j)
          if (std::find(c_free_.begin(), c_free_.end(), j) == c_free_.end()) y -= c(j) * rows[r][j];
        for (std::size_t u = 0; u < c_free_.size(); ++u) {
          atb(long(u)) += w[r] * rows[r][c_free_[u]] * y;
          for (std::size_t v = 0; v < c_free_.size(); ++v)
            ata(long(u), long(v)) += w[r] * rows[r][c_free_[u]] * rows[r][c_free_[v]];
        }
      }
      const Eigen::VectorXd sol = ata.completeOrthogonalDecomposition().solve(atb);
      for (std::size_t u = 0; u < c_free_.size(); ++u) c(c_free_[u]) = sol(long(u));
    }
    // Residuals and a Huber-type reweighting for the second pass.
    std::vector<double> res(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r)
      res[r] = rows[r][3] - (c(0) * rows[r][0] + c(1) * rows[r][1] + c(2) * rows[r][2]);
    sse = detail::huber_reweight(res, &w);
  }
  *c_out = c;
  return sse;
}

double EquationErrorStart::search_time_constant(double delay, int n_grid, int n_golden) {
  double tm = p_.actuator.motor_lag;
  Vec3<double> c;
  if (!tm_free_) return tm;
  const FreeParameter* f = find_free(opt_, IdentParam::T_m);
  const double lo = std::max(f->lower, 1e-3), hi = std::min(f->upper, kLagSearchMax);
  if (!(lo < hi)) return tm;
  double best = std::numeric_limits<double>::infinity();
  int best_i = 0;
  std::vector<double> grid(static_cast<std::size_t>(n_grid));
  for (int i = 0; i < n_grid; ++i) {
    grid[std::size_t(i)] = lo * std::pow(hi / lo, double(i) / (n_grid - 1));
    const double e = fit_thrust(grid[std::size_t(i)], delay, &c);
    if (e < best) { best = e; best_i = i; }
  }
  const auto [a, b] = golden_section([&](double x) { return fit_thrust(std::exp(x), delay, &c); },
                                     std::log(grid[std::size_t(std::max(best_i - 1, 0))]),
                                     std::log(grid[std::size_t(std::min(best_i + 1, n_grid - 1))]), n_golden);
  tm = std::exp(0.5 * (a + b));
  if (fit_thrust(tm, delay, &c) > best) tm = grid[std::size_t(best_i)];
  return tm;
}

void EquationErrorStart::set_thrust(QuadParams* q, double tm, const Vec3<double>& c) const {
  if (tm_free_) q->actuator.motor_lag = clamp_to(opt_, IdentParam::T_m, tm);
  for (int j : c_free_) {
    const double v = clamp_to(opt_, kThrustParams[j], c(j));
    if (j == 0) q->actuator.c0 = v;
    if (j == 1) q->actuator.c1 = v;
    if (j == 2) q->actuator.c2 = v;
  }
}

void EquationErrorStart::differentiate_rates() { rates_ = local_rate_derivatives(log_, segments_, 8); }

double EquationErrorStart::fit_torque(const QuadParams& pt, double delay, QVec* q_out) {
  *q_out = q0_;
  if (rates_.empty()) return 0.0;
  const auto a = lag_for(pt.actuator.motor_lag, delay);
  QuadParams p_unit_yaw = pt;
  p_unit_yaw.layout.yaw_per_thrust = 1.0;
  const Mat4<double> mix = wrench_matrix(p_unit_yaw.layout);
  struct Row { QVec coef; double rhs; int axis; };
  std::vector<Row> rows;
  rows.reserve(3 * rates_.size());
  for (const auto& rs : rates_) {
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
    const double tq = r.axis == 2 ? r.coef(3) * q0_(3) : r.rhs;
    ms(r.axis) += tq * tq;
    cnt(r.axis) += 1.0;
  }
  Vec3<double> wgt;
  for (int i = 0; i < 3; ++i) wgt(i) = 1.0 / std::sqrt(std::max(ms(i) / std::max(cnt(i), 1.0), 1e-300));
  // Solve for δ = (q − q0_)/scale (minimum norm in directions the data do not fix).
  const long nq = long(q_free_.size());
  Eigen::MatrixXd ata(nq, nq);
  Eigen::VectorXd atb(nq);
  std::vector<double> wr(rows.size(), 1.0);
  QVec q = q0_;
  double sse = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    if (pass < 2) {
      ata.setZero();
      atb.setZero();
      Eigen::VectorXd x(nq);
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const double wa = wgt(rows[r].axis);
        const double y = wa * (rows[r].rhs - rows[r].coef.dot(q0_));
        for (long u = 0; u < nq; ++u) x(u) = wa * rows[r].coef(q_free_[std::size_t(u)]) * qscale_(q_free_[std::size_t(u)]);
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
      q = q0_;
      for (long u = 0; u < nq; ++u) q(q_free_[std::size_t(u)]) += delta(u) * qscale_(q_free_[std::size_t(u)]);
    }
    std::vector<double> res(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) res[r] = wgt(rows[r].axis) * (rows[r].rhs - rows[r].coef.dot(q));
    sse = detail::huber_reweight(res, &wr);
  }
  *q_out = q;
  return sse;
}

void EquationErrorStart::search_delay(double* delay, double* tm) {
  Vec3<double> c;
  const FreeParameter* f = find_free(opt_, IdentParam::delay);
  const double lo = std::max(f->lower, 0.0);
  const double hi = std::isfinite(f->upper) ? f->upper : lo + 0.1;
  const double step = std::max(median_step(log_), (hi - lo) / 20.0);
  double best = std::numeric_limits<double>::infinity();
  for (double d = lo; d <= hi + 1e-12; d += step) {
    const double tmd = search_time_constant(d, 12, 16);
    const double e_thrust = fit_thrust(tmd, d, &c);
    double e = e_thrust;
    if (!rates_.empty()) {
      QuadParams pd = p_;
      set_thrust(&pd, tmd, c);
      QVec qd;
      e = fit_torque(pd, d, &qd);
    }
    if (e < best) { best = e; *delay = d; *tm = tmd; }
  }
}

QuadParams EquationErrorStart::run(ModelTerms* terms_out) {
  if (terms_out) *terms_out = terms_;
  if (segments_.empty()) return p_;
  prepare();
  double delay = terms_.delay;
  Vec3<double> c;
  double tm = search_time_constant(delay, 24, 30);
  if (delay_free_) {
    search_delay(&delay, &tm);
    terms_.delay = clamp_to(opt_, IdentParam::delay, delay);
  }
  fit_thrust(tm, delay, &c);
  set_thrust(&p_, tm, c);
  if (!q_free_.empty()) {
    QVec q;
    fit_torque(p_, delay, &q);
    for (int j : q_free_) {
      double v = q(j);
      if (j < 4 && !(v > 0.0)) v = q0_(j);  // an inertia or K_τ must stay positive
      if (j == 4 && v < 0.0) v = 0.0;
      set_param(&p_, &terms_, kTorqueParams[j], clamp_to(opt_, kTorqueParams[j], v));
    }
  }
  if (terms_out) *terms_out = terms_;
  return p_;
}

}  // namespace

QuadParams equation_error_estimate(const FlightLog& log, const std::vector<Segment>& segments,
                                   const IdentificationOptions& opt, ModelTerms* terms_out) {
  return EquationErrorStart(log, segments, opt).run(terms_out);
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

}  // namespace qcd::design
