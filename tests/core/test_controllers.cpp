// Controllers of SPEC §5 (issue 4): the closed loops of the three laws against
// independent integrations of their ideal sliding dynamics, the integer limit
// of PFOID-SMC-BS against a PID-SMC-BS written here with a plain integral,
// and compilation for ceres::Jet (automatic differentiation through a run).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <functional>
#include <vector>

#include "core/closed_loop.hpp"
#include "core/open_loop.hpp"

namespace qcd {
namespace {

// A full-memory Grünwald–Letnikov operator (SPEC §6), private to this test:
// D^α f(t_n) ≈ h^(−α) Σ_{j=0}^{n} w_j f(t_{n−j}), w_0 = 1, w_j = w_{j−1}(1 − (α+1)/j).
template <class T>
class TestGl {
 public:
  TestGl(const T& order, double h) : order_(order), scale_(pow(T(h), -order)) {}
  T step(const T& v) {
    history_.push_back(v);
    const std::size_t n = history_.size();
    while (weights_.size() < n) {
      const double j = double(weights_.size());
      weights_.push_back(weights_.empty() ? T(1.0) : T(weights_.back() * (T(1.0) - (order_ + T(1.0)) / T(j))));
    }
    T sum(0.0);
    for (std::size_t j = 0; j < n; ++j) sum += weights_[j] * history_[n - 1 - j];
    return scale_ * sum;
  }

 private:
  static T pow(const T& x, const T& y) {
    using std::pow;
    return pow(x, y);
  }
  T order_, scale_;
  std::vector<T> weights_, history_;
};

// The operator with its rate: value = GL of order α, rate = its backward
// difference, which is exactly GL of order α + 1 (the weights of (1 − z)^(α+1)
// are the backward difference of those of (1 − z)^α).
template <class T>
class TestGlWithRate {
 public:
  struct Out {
    T value, rate;
  };
  TestGlWithRate(const T& order, double h) : gl_(order, h), h_(h) {}
  Out step(const T& v) {
    const T value = gl_.step(v);
    const T rate = (value - previous_) / h_;
    previous_ = value;
    return {value, rate};
  }

 private:
  TestGl<T> gl_;
  double h_;
  T previous_ = T(0.0);
};

template <class T>
typename FlightController<T, TestGlWithRate<T>>::OperatorFactory gl_factory(double h) {
  return [h](const T& order) { return TestGlWithRate<T>(order, h); };
}

// The plant of the sliding-dynamics tests equals the controller's model: no
// rotor lag (the controller's u is applied as computed, as the ideal closed
// loop assumes) and Jr = 0. With the lag at 0 the simulator switches the
// rotors at the start of each period, after the controller has read Ω̄ from
// the previous period, so the gyroscopic term Jr·θ̇·Ω̄ would differ between
// the controller's f and the plant's; the ideal ODE holds only when they agree.
QuadParams exact_vehicle() {
  QuadParams p = paper_params();
  p.actuator.motor_lag = 0.0;  // thrust as commanded (the seed's plant)
  p.actuator.speed_lag = 0.0;  // and no lag on the speeds either
  p.Jr = 0.0;
  return p;
}

struct LoggedRun {
  SimResult result;
  std::vector<double> t;
  std::array<std::vector<double>, kChannelCount> s, s_dot, u;
};

// Runs with the shipped operators (cfg.fractional, default SOE).
LoggedRun run_case(const ControllerConfig<double>& cfg, const QuadParams& plant, const Vec12<double>& x0,
             const FlightReference<double>& hold, double duration, double dt) {
  SimOptions opt;
  opt.duration = duration;
  opt.dt_ctrl = dt;
  NoDisturbance<double> none;
  LoggedRun run;
  const auto reference = [&](double) { return hold; };
  run.result = run_closed_loop(plant, cfg, reference, none, opt, x0,
                                                       [&](const ClosedLoopView<double>& v) {
                                                         run.t.push_back(v.step.t);
                                                         for (int c = 0; c < kChannelCount; ++c) {
                                                           run.s[c].push_back(v.channels[c].s);
                                                           run.s_dot[c].push_back(v.channels[c].s_dot);
                                                           run.u[c].push_back(v.channels[c].u);
                                                         }
                                                       });
  return run;
}

// Fine RK4 integration of the ideal sliding dynamics, sampled every dt.
// second order: s̈ = −c s − K tanh(ṡ/Φ); first order: ṡ = −c s − K tanh(s/Φ).
struct Ideal {
  std::vector<double> s, s_dot;
};
Ideal integrate_ideal(bool second_order, double c, double big_k, double phi, double s0, double v0, double dt,
                      std::size_t samples) {
  const int fine = 20;
  const double h = dt / fine;
  Ideal out;
  Eigen::Vector2d y(s0, v0);
  const auto f = [&](double, const Eigen::Vector2d& z) {
    if (second_order) return Eigen::Vector2d(z(1), -c * z(0) - big_k * std::tanh(z(1) / phi));
    const double sd = -c * z(0) - big_k * std::tanh(z(0) / phi);
    return Eigen::Vector2d(sd, 0.0);
  };
  for (std::size_t k = 0; k < samples; ++k) {
    out.s.push_back(y(0));
    out.s_dot.push_back(second_order ? y(1) : -c * y(0) - big_k * std::tanh(y(0) / phi));
    for (int j = 0; j < fine; ++j) y = rk4_step(f, 0.0, y, h);
  }
  return out;
}

struct SlidingError {
  double s = 0.0, s_dot = 0.0;          // max |logged − ideal|
  double tol_s = 0.0, tol_s_dot = 0.0;  // the tolerances derived below
};

// Tolerance, derived from dt_ctrl = h. The ideal ODE is the continuous closed
// loop; the run is its sampled realisation, in which the reaching law's
// right-hand side is evaluated at t_k and held for one period (zero-order
// hold), i.e. it acts h/2 late on average. A signal y obeying a law with
// Lipschitz rate L (|ẏ| ≤ L|y|) then deviates by about (h/2)·L·max|y|; we
// allow twice that, h·L·max|y|:
//  - the fast rate of every reaching law is L = c + K/Φ (c = kd·β·λ, K = kd·β·k,
//    without kd for SMC-BS), the slope of c·s + K·tanh(s/Φ) at 0;
//  - second order (PFOID): ṡ obeys s̈ = −c s − K tanh(ṡ/Φ) → tol(ṡ) = h·L·max|ṡ|,
//    and s = ∫ṡ picks up half a period of ṡ → tol(s) = h·max|ṡ|;
//  - first order: tol(σ) = h·L·max|σ|; the logged σ̇ is a backward difference of
//    σ, which also sees the held input through σ's position term (kp·e for
//    PID-SMC, η·e for SMC-BS) at a rate kp/kd resp. η relative to σ̇, so
//    tol(σ̇) = h·(L + kp/kd)·max|σ̇| (resp. h·(L + η)·max|σ̇|).
// Separately each test checks the first-order claim itself: at h/2 the
// deviation of s is below 0.7 of that at h.
SlidingError compare(const ControllerConfig<double>& cfg, const LoggedRun& run, int c, double dt) {
  const Vec6<double> beta = channel_input_gains(cfg.nominal);
  const ChannelGains<double>& g = cfg.gains[c];
  const double phi = cfg.boundary_layer;
  const bool second = cfg.type == ControllerType::pfoid_smc_bs;
  const double kd = cfg.type == ControllerType::smc_bs ? 1.0 : g.kd;
  const double lin = kd * beta(c) * g.lambda, big_k = kd * beta(c) * g.k;
  const double rate = lin + big_k / phi;
  const Ideal ideal = integrate_ideal(second, lin, big_k, phi, run.s[c][0], run.s_dot[c][0], dt, run.t.size());
  // a first-order law's logged rate is a backward difference from the second sample on:
  // compare it with the ideal mean rate over the same step
  const std::size_t first = second ? 0 : 1;
  SlidingError err;
  double peak_s = 0.0, peak_rate = 0.0;
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    err.s = std::max(err.s, std::abs(run.s[c][k] - ideal.s[k]));
    peak_s = std::max(peak_s, std::abs(ideal.s[k]));
    peak_rate = std::max(peak_rate, std::abs(ideal.s_dot[k]));
    if (k >= first) {
      const double ideal_rate = second ? ideal.s_dot[k] : (ideal.s[k] - ideal.s[k - 1]) / dt;
      err.s_dot = std::max(err.s_dot, std::abs(run.s_dot[c][k] - ideal_rate));
    }
  }
  if (second) {
    err.tol_s = dt * peak_rate;
    err.tol_s_dot = dt * rate * peak_rate;
  } else {
    const double position_rate = cfg.type == ControllerType::pid_smc ? g.kp / g.kd : g.eta;
    err.tol_s = dt * rate * peak_s;
    err.tol_s_dot = dt * (rate + position_rate) * peak_rate;
  }
  return err;
}

ControllerConfig<double> tanh_config(ControllerType type, double phi) {
  ControllerConfig<double> cfg = seed_controller_config(type);
  cfg.nominal = exact_vehicle();
  cfg.switching = Switching::tanh;
  cfg.boundary_layer = phi;
  return cfg;
}

struct SlidingCase {
  ControllerType type;
  double phi;  // boundary layer: at least 2·kd·β·k·dt_ctrl for every channel checked (SPEC §5)
};

class SlidingDynamics : public ::testing::TestWithParam<SlidingCase> {};

TEST_P(SlidingDynamics, AttitudeStepFromHoverFollowsIdealOde) {
  const SlidingCase sc = GetParam();
  const ControllerConfig<double> cfg = tanh_config(sc.type, sc.phi);
  Vec12<double> x0 = Vec12<double>::Zero();
  x0(kPhi) = 0.1;
  x0(kTheta) = -0.08;
  x0(kPsi) = 0.1;
  FlightReference<double> hover;  // at the origin, ψd = 0
  const double duration = 3.0;
  std::array<SlidingError, 3> coarse, fine;
  for (double dt : {1e-3, 5e-4}) {
    const LoggedRun run = run_case(cfg, exact_vehicle(), x0, hover, duration, dt);
    ASSERT_EQ(run.result.status, SimStatus::ok) << run.result.reason;
    for (int c : {kChPhi, kChTheta, kChPsi}) {
      const SlidingError e = compare(cfg, run, c, dt);
      (dt == 1e-3 ? coarse : fine)[c] = e;
    }
  }
  for (int c : {kChPhi, kChTheta, kChPsi}) {
    const SlidingError& e = coarse[c];
    EXPECT_LT(e.s, e.tol_s) << kChannelNames[c] << ": s deviates " << e.s;
    EXPECT_LT(e.s_dot, e.tol_s_dot) << kChannelNames[c] << ": s_dot deviates " << e.s_dot;
    EXPECT_LT(fine[c].s, 0.7 * e.s) << kChannelNames[c] << ": not first order in dt (" << e.s << " -> " << fine[c].s << ")";
    std::printf("%s %s: max|ds| %.3g (tol %.3g; dt/2: %.3g), max|ds_dot| %.3g (tol %.3g; dt/2: %.3g)\n",
                std::string(to_string(sc.type)).c_str(), std::string(kChannelNames[c]).c_str(), e.s, e.tol_s,
                fine[c].s, e.s_dot, e.tol_s_dot, fine[c].s_dot);
  }
}

// A pure vertical step (x, y, attitude stay at 0, so cφcθ = 1 and the z
// channel is exactly z̈ = az); the step is small enough that the thrust never
// reaches the position loop's floor a_g = 0.1 g (checked), where the ideal
// ODE would stop applying.
TEST_P(SlidingDynamics, VerticalStepFollowsIdealOde) {
  const SlidingCase sc = GetParam();
  const ControllerConfig<double> cfg = tanh_config(sc.type, sc.phi);
  FlightReference<double> step;
  step.pos(2) = 0.05;
  std::array<SlidingError, 2> err;
  for (int i = 0; i < 2; ++i) {
    const double dt = i == 0 ? 1e-3 : 5e-4;
    const LoggedRun run = run_case(cfg, exact_vehicle(), Vec12<double>::Zero(), step, 6.0, dt);
    ASSERT_EQ(run.result.status, SimStatus::ok) << run.result.reason;
    for (double az : run.u[kChZ]) ASSERT_GT(az + cfg.nominal.g, 0.1 * cfg.nominal.g) << "thrust floor reached";
    err[i] = compare(cfg, run, kChZ, dt);
  }
  EXPECT_LT(err[0].s, err[0].tol_s) << "s deviates " << err[0].s;
  EXPECT_LT(err[0].s_dot, err[0].tol_s_dot) << "s_dot deviates " << err[0].s_dot;
  EXPECT_LT(err[1].s, 0.7 * err[0].s) << "not first order in dt (" << err[0].s << " -> " << err[1].s << ")";
  std::printf("%s z: max|ds| %.3g (tol %.3g; dt/2: %.3g), max|ds_dot| %.3g (tol %.3g; dt/2: %.3g)\n",
              std::string(to_string(sc.type)).c_str(), err[0].s, err[0].tol_s, err[1].s, err[0].s_dot,
              err[0].tol_s_dot, err[1].s_dot);
}

INSTANTIATE_TEST_SUITE_P(ThreeLaws, SlidingDynamics,
                         ::testing::Values(SlidingCase{ControllerType::pfoid_smc_bs, 0.5},
                                           SlidingCase{ControllerType::pid_smc, 0.5},
                                           SlidingCase{ControllerType::smc_bs, 1.0}),
                         [](const auto& info) { return std::string(to_string(info.param.type)); });

// ---------------------------------------------------------------------------
// The integer limit: with a = 1 and kf = 0, σ = kp e + ki ∫e + kd ε and
// u = [−γṡ + kp ė + ki e + kd(ξ̈d − f + η ė)]/(β kd) + λ s + k sign(ṡ):
// PID-SMC-BS, written here from SPEC §5 with a plain running integral.
class IntegerPidSmcBs {
 public:
  IntegerPidSmcBs(const ControllerConfig<double>& cfg, double h)
      : cfg_(cfg), h_(h), beta_(channel_input_gains(cfg.nominal)), phi_f_(cfg.filter_omega, h),
        theta_f_(cfg.filter_omega, h) {}

  Vec4<double> command(const FlightReference<double>& r, const Vec12<double>& x, double omega_bar) {
    const bool hold = cfg_.anti_windup && limited_;
    const double az = law(kChZ, r.pos(2) - x(kZ), r.vel(2) - x(kZDot), r.acc(2), 0.0, false);
    const double ax = law(kChX, r.pos(0) - x(kX), r.vel(0) - x(kXDot), r.acc(0), 0.0, hold);
    const double ay = law(kChY, r.pos(1) - x(kY), r.vel(1) - x(kYDot), r.acc(1), 0.0, hold);
    const auto att = position_loop(ax, ay, az, x(kPsi), x(kPhi), x(kTheta), cfg_.nominal.m, cfg_.nominal.g,
                                   cfg_.max_tilt);
    limited_ = att.tilt_limited;
    const auto pr = phi_f_.step(att.phi_d);
    const auto tr = theta_f_.step(att.theta_d);
    const Vec3<double> f = rotational_drift(cfg_.nominal, x, omega_bar);
    return Vec4<double>(att.uz, law(kChPhi, pr.value - x(kPhi), pr.rate - x(kPhiDot), pr.accel, f(0), false),
                        law(kChTheta, tr.value - x(kTheta), tr.rate - x(kThetaDot), tr.accel, f(1), false),
                        law(kChPsi, r.psi - x(kPsi), r.psi_dot - x(kPsiDot), r.psi_ddot, f(2), false));
  }

 private:
  double law(int c, double e, double e_dot, double ref_acc, double f, bool hold) {
    const ChannelGains<double>& g = cfg_.gains[c];
    if (!hold) integral_[c] += h_ * e;
    const double de = hold ? 0.0 : e;
    const double sigma = g.kp * e + g.ki * integral_[c] + g.kd * (e_dot + g.eta * e);
    const double s_dot = -g.gamma * s_[c] + sigma;
    const double sgn = s_dot > 0 ? 1.0 : (s_dot < 0 ? -1.0 : 0.0);
    const double u = (-g.gamma * s_dot + g.kp * e_dot + g.ki * de + g.kd * (ref_acc - f + g.eta * e_dot)) /
                         (beta_(c) * g.kd) +
                     g.lambda * s_[c] + g.k * sgn;
    if (!hold) s_[c] += h_ * s_dot;
    return u;
  }
  ControllerConfig<double> cfg_;
  double h_;
  Vec6<double> beta_;
  CommandFilter<double> phi_f_, theta_f_;
  std::array<double, kChannelCount> integral_{}, s_{};
  bool limited_ = false;
};

TEST(PfoidSmcBs, IntegerOrdersEqualPidSmcBsWithPlainIntegral) {
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  for (auto& g : cfg.gains) {
    g.a = 1.0;
    g.kf = 0.0;
  }
  cfg.fractional.method = FractionalMethod::gl;  // SOE realises orders in (−1, 2) only; I^1 is order −1
  // With a 20 ms motor lag and Jr: the two controllers must agree anyway. Not
  // the seed's plant: there the seed's relays (thrust as commanded, negative
  // rotor thrusts) make the loop so sensitive that one rounding difference in
  // a sign() decision moves the trajectory (measured: 26 in φ̇ after 4 s);
  // this test compares the controllers, not that sensitivity.
  QuadParams plant = paper_params();
  plant.actuator.motor_lag = 0.02;
  SimOptions opt;
  opt.duration = 4.0;
  opt.dt_ctrl = 1e-3;
  const double h = opt.dt_ctrl;
  FlightReference<double> target;
  target.pos << 0.3, -0.2, 0.4;
  const auto reference = [&](double) { return target; };
  NoDisturbance<double> none;
  std::vector<Vec12<double>> a, b;
  const Vec12<double> zero = Vec12<double>::Zero();
  const SimResult ra = run_closed_loop(
      plant, cfg, reference, none, opt, zero,
      [&](const ClosedLoopView<double>& v) { a.push_back(v.step.state.head<12>()); });
  IntegerPidSmcBs integer(cfg, h);
  struct Adapter {
    IntegerPidSmcBs& c;
    const FlightReference<double>& r;
    Vec4<double> command(double, const Vec12<double>& x, double ob) { return c.command(r, x, ob); }
  } adapter{integer, target};
  const SimResult rb = simulate(plant, opt, zero, adapter, none,
                                [&](const StepView<double>& s) { b.push_back(s.state.head<12>()); });
  ASSERT_EQ(ra.status, SimStatus::ok);
  ASSERT_EQ(rb.status, SimStatus::ok);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-9) << "largest state difference over the run";
  EXPECT_GT(a.back()(kZ), 0.1) << "the run went somewhere";  // not a trivially idle comparison
}

// The shipped default (SOE operators, tolerance 1e-6) against the same
// controller on this file's full-memory GL: the SOE promise is a relative
// weight error ≤ 1e-6 against GL, so the operator outputs agree to ~1e-6 of
// their size. The seed's gains drive the vehicle into a fast limit cycle (the
// x/y switching gain k = 20 m/s² against the attitude lag, ±0.5 rad of roll),
// which amplifies any difference over time, so the comparison runs 0.4 s, in
// which a perturbation grows by less than ~10: the states must agree to 1e-5
// (rad, m), while a wrong order would differ by far more (checked: a = 0.7
// instead of 0.8 moves the states by > 1e-3).
TEST(PfoidSmcBs, SoeOperatorsMatchFullMemoryGl) {
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  cfg.switching = Switching::tanh;
  cfg.boundary_layer = 0.5;
  const QuadParams plant = paper_params();
  SimOptions opt;
  opt.duration = 0.4;
  FlightReference<double> target;
  target.pos << 0.3, -0.2, 0.4;
  const auto reference = [&](double) { return target; };
  NoDisturbance<double> none;
  const Vec12<double> x0 = Vec12<double>::Zero();
  const auto collect = [](std::vector<Vec12<double>>* out) {
    return [out](const ClosedLoopView<double>& v) { out->push_back(v.step.state.head<12>()); };
  };
  std::vector<Vec12<double>> soe, gl, other;
  run_closed_loop(plant, cfg, reference, none, opt, x0, collect(&soe));
  run_closed_loop<double, TestGlWithRate<double>>(plant, cfg, gl_factory<double>(opt.dt_ctrl), reference, none, opt,
                                                  x0, collect(&gl));
  ControllerConfig<double> shifted = cfg;
  for (auto& g : shifted.gains) g.a = 0.7;
  run_closed_loop(plant, shifted, reference, none, opt, x0, collect(&other));
  ASSERT_EQ(soe.size(), gl.size());
  double worst = 0.0, moved = 0.0;
  for (std::size_t k = 0; k < soe.size(); ++k) {
    worst = std::max(worst, (soe[k] - gl[k]).cwiseAbs().maxCoeff());
    moved = std::max(moved, (other[k] - gl[k]).cwiseAbs().maxCoeff());
  }
  std::printf("SOE vs full GL: max state difference %.3g; with a = 0.7: %.3g\n", worst, moved);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(moved, 1e-3);
}

// ---------------------------------------------------------------------------
// Jet instantiation: the whole closed loop runs on ceres::Jet with the gains
// as the differentiated variables; the Jet's real part equals the double run
// and its derivative matches a central difference.
using Jet2 = ceres::Jet<double, 2>;

template <class T>
T final_height_error(const T& kp_z, const T& k_phi, double duration) {
  ControllerConfig<T> cfg = seed_controller_config(ControllerType::pfoid_smc_bs).cast<T>();
  cfg.gains[kChZ].kp = kp_z;
  cfg.gains[kChPhi].k = k_phi;
  cfg.switching = Switching::tanh;
  cfg.boundary_layer = T(0.5);
  const QuadParamsTpl<T> plant = paper_params().cast<T>();
  SimOptions opt;
  opt.duration = duration;
  FlightReference<T> target;
  target.pos << T(0.2), T(0.1), T(0.5);
  NoDisturbance<T> none;
  T cost(0.0);
  Vec12<T> x0 = Vec12<T>::Zero();
  x0(kPhi) = T(0.05);
  run_closed_loop<T, TestGlWithRate<T>>(plant, cfg, gl_factory<T>(opt.dt_ctrl), [&](double) { return target; }, none, opt, x0,
                                [&](const ClosedLoopView<T>& v) {
                                  const T ez = v.channels[kChZ].err, ep = v.channels[kChPhi].err;
                                  cost += T(opt.dt_ctrl) * (ez * ez + ep * ep);
                                });
  return cost;
}

TEST(ClosedLoopJet, GradientOfCostMatchesCentralDifference) {
  const double duration = 0.5, kp = 10.0, k = 19.0;
  Jet2 kpj(kp, 0), kj(k, 1);
  const Jet2 cost = final_height_error(kpj, kj, duration);
  const double plain = final_height_error(kp, k, duration);
  EXPECT_NEAR(cost.a, plain, 1e-12 * std::abs(plain));
  const double step_kp = 1e-5, step_k = 1e-5;
  const double d_kp = (final_height_error(kp + step_kp, k, duration) - final_height_error(kp - step_kp, k, duration)) /
                      (2 * step_kp);
  const double d_k = (final_height_error(kp, k + step_k, duration) - final_height_error(kp, k - step_k, duration)) /
                     (2 * step_k);
  EXPECT_NEAR(cost.v(0), d_kp, 1e-5 * std::abs(d_kp) + 1e-9);
  EXPECT_NEAR(cost.v(1), d_k, 1e-5 * std::abs(d_k) + 1e-9);
}

}  // namespace
}  // namespace qcd
