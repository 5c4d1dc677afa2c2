// The two lags of SPEC §2 (issue 15) against closed forms: the speed lag of
// `ideal` rotors applies the thrust as commanded and lags only the speeds in
// Ω̄; the motor lag lags the thrust itself. Flyaways and negative thrust
// requests are reported (SPEC §10).
#include <gtest/gtest.h>

#include <cmath>

#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "core/open_loop.hpp"
#include "core/params.hpp"
#include "core/simulate.hpp"
#include "core/trajectories.hpp"

namespace qcd {
namespace {

struct Recorder {
  std::vector<double> t;
  std::vector<PlantVec<double>> x;
  std::vector<Vec4<double>> inputs, speeds;
  std::vector<double> omega_bar;
  void operator()(const StepView<double>& s) {
    t.push_back(s.t);
    x.push_back(s.state);
    inputs.push_back(s.rotors.inputs);
    speeds.push_back(s.rotors.speeds);
    omega_bar.push_back(s.rotors.omega_bar);
  }
};

// Hover thrust until t_step, then 1.3 × hover (and a small yaw torque so
// that Ω̄ changes), held: an open-loop step of every rotor's command.
SimResult run_thrust_step(const QuadParams& p, double t_step, double duration, Recorder* rec) {
  const double hover = p.m * p.g;
  OpenLoopInputs<double> inputs({0.0, t_step}, {Vec4<double>(hover, 0, 0, 0), Vec4<double>(1.3 * hover, 0, 0, 2e-3)});
  NoDisturbance<double> none;
  SimOptions opt;
  opt.duration = duration;
  opt.dt_ctrl = 1e-3;
  return simulate(p, opt, Vec12<double>::Zero().eval(), inputs, none, *rec);
}

// Per-rotor thrust of the "+" layout from u = [uz, 0, 0, uψ]: f = uz/4 ± uψ/(4 K_τ).
Vec4<double> plus_thrusts(const QuadParams& p, double uz, double u_psi) {
  const double d = u_psi / (4.0 * p.layout.yaw_per_thrust);
  return Vec4<double>(uz / 4 + d, uz / 4 - d, uz / 4 + d, uz / 4 - d);
}

TEST(PlantLags, SpeedLagAppliesThrustAsCommandedAndLagsOnlyTheSpeeds) {
  const QuadParams p = paper_params();  // the seed's plant: speed lag 20 ms, no motor lag
  ASSERT_FALSE(p.actuator.thrust_lagged());
  ASSERT_DOUBLE_EQ(p.actuator.speed_lag, 0.02);
  Recorder rec;
  const double t_step = 0.5;
  ASSERT_EQ(run_thrust_step(p, t_step, 0.7, &rec).status, SimStatus::ok);
  const Vec4<double> f1 = plus_thrusts(p, p.m * p.g, 0.0), f2 = plus_thrusts(p, 1.3 * p.m * p.g, 2e-3);
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const double t = rec.t[k];
    // The applied thrust is the command from the very step it changes.
    EXPECT_NEAR(rec.inputs[k](kUz), t < t_step - 1e-9 ? p.m * p.g : 1.3 * p.m * p.g, 1e-12) << t;
    // Each speed follows sqrt(f/kf) through the first-order lag:
    // Ω(t) = Ω2 + (Ω1 − Ω2) e^{−(t − t_step)/T_s}; RK4 at h/T = 0.05 is exact to ~1e-9.
    for (int i = 0; i < 4; ++i) {
      const double w1 = std::sqrt(f1(i) / p.kf), w2 = std::sqrt(f2(i) / p.kf);
      const double expect = t < t_step - 1e-9 ? w1 : w2 + (w1 - w2) * std::exp(-(t - t_step) / 0.02);
      EXPECT_NEAR(rec.speeds[k](i), expect, 1e-6 * w2) << "rotor " << i << " t = " << t;
    }
  }
  // z: with the thrust as commanded, z̈ = 0.3 g exactly from t_step (Jr does not enter z).
  const double tau = rec.t.back() - t_step;
  EXPECT_NEAR(rec.x.back()(kZ), 0.5 * 0.3 * p.g * tau * tau, 1e-9);
}

TEST(PlantLags, MotorLagLagsTheThrustItself) {
  QuadParams p = paper_params();
  p.actuator.motor_lag = 0.03;
  ASSERT_TRUE(p.actuator.thrust_lagged());
  Recorder rec;
  const double t_step = 0.5, tm = 0.03;
  ASSERT_EQ(run_thrust_step(p, t_step, 0.7, &rec).status, SimStatus::ok);
  const Vec4<double> f1 = plus_thrusts(p, p.m * p.g, 0.0), f2 = plus_thrusts(p, 1.3 * p.m * p.g, 2e-3);
  // RK4 on the linear lag ḟ = (f2 − f)/T_m multiplies f − f2 by exactly
  // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, z = −h/T_m, per step: the discrete
  // solution in closed form. It differs from e^{−τ/T_m} by ≈ n·|z|⁵/120 ≈ 1e-8
  // after n = 20 steps, which the second assertion bounds.
  const double z = -1e-3 / tm, r4 = 1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const double t = rec.t[k];
    const long n = std::lround((t - t_step) / 1e-3);
    const double decay = n <= 0 ? 1.0 : std::pow(r4, double(n));
    // uz(t) = 1.3 mg − 0.3 mg·decay
    EXPECT_NEAR(rec.inputs[k](kUz), 1.3 * p.m * p.g - 0.3 * p.m * p.g * decay, 1e-12) << t;
    if (n > 0) {
      EXPECT_NEAR(decay, std::exp(-(t - t_step) / tm), double(n) * std::pow(std::abs(z), 5) / 120 * 1.01) << t;
    }
    // and Ω̄ from the lagged thrusts: Σ dir_i sqrt(f_i(t)/kf)
    double ob = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double f = f2(i) + (f1(i) - f2(i)) * decay;
      ob += p.layout.rotors[i].spin * std::sqrt(f / p.kf);
    }
    EXPECT_NEAR(rec.omega_bar[k], ob, 1e-9) << t;
  }
  // z̈ = (uz(t)/m − g): z(τ) = 0.3 g (τ²/2 − T_m τ + T_m²(1 − e^{−τ/T_m})),
  // to RK4's error on the lag (1e-8 of the thrust over 200 steps: < 1e-9 m).
  const double tau = rec.t.back() - t_step;
  const double zc = 0.3 * p.g * (0.5 * tau * tau - tm * tau + tm * tm * (1.0 - std::exp(-tau / tm)));
  EXPECT_NEAR(rec.x.back()(kZ), zc, 1e-9);
}

// SPEC §2 / issue 15: with Jr = 0 (Ω̄ does not act) the speed-lag plant and a
// motor-lag plant with T_m = 0 are the same vehicle. The motor-lag plant here
// is `quadratic` rotors with T_m = 0 and a speed range that never clamps: its
// thrust takes the path f → Ω = sqrt(f/kf) → kf·Ω², a different code path.
// Quadratic rotors cannot push (Ω² ≥ 0) where ideal ones apply a negative
// thrust as commanded, so the run is one that never asks for it (checked):
// a smoothed step, a smooth law, moderate disturbances.
TEST(PlantLags, SpeedLagEqualsZeroMotorLagWithoutGyroscopicTerm) {
  QuadParams speed = paper_params();
  speed.Jr = 0.0;
  QuadParams motor = speed;
  motor.actuator.kind = ActuatorKind::quadratic;
  motor.actuator.motor_lag = 0.0;
  motor.actuator.omega_max = 1e5;
  ASSERT_TRUE(motor.actuator.thrust_lagged());
  ControllerConfig<double> cfg = seed_controller_config(ControllerType::pfoid_smc_bs);
  cfg.nominal = speed;
  // A smooth law (switching, tilt limit, anti-windup), so that rounding cannot flip a decision.
  cfg.switching = Switching::tanh;
  cfg.boundary_layer = 2.0;
  cfg.smooth_limits = true;
  DisturbanceOptions d;
  d.external_scale = 0.05;
  d.gust.enabled = true;
  const ReferenceTrajectory step = StepTrajectory(Vec3<double>::Zero(), Vec3<double>(0.5, -0.4, 0.3), 4.0, 0.0);
  const auto reference = [&](double t) { return to_flight_reference(evaluate(step, t)); };
  SimOptions opt;
  opt.duration = 20.0;
  auto run = [&](const QuadParams& plant, std::vector<Vec12<double>>* xs) {
    DisturbanceModel<double> dist(d, plant);
    return run_closed_loop(plant, cfg, reference, dist, opt, Vec12<double>::Zero().eval(),
                           [&](const ClosedLoopView<double>& v) { xs->push_back(v.step.state.head<12>()); });
  };
  std::vector<Vec12<double>> a, b;
  const SimResult ra = run(speed, &a), rb = run(motor, &b);
  ASSERT_EQ(ra.status, SimStatus::ok);
  ASSERT_EQ(rb.status, SimStatus::ok);
  ASSERT_EQ(ra.negative_thrust_steps, 0);
  ASSERT_FALSE(rb.saturated);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(a.back()(kX), 0.3);  // the run went somewhere (to the step, less a disturbance offset)
}

// SPEC §10: a flyaway is `diverged` with its reason and time. Constant
// thrust 1 + a/g times hover from rest: z = ½ a t², so the 50 m limit on the
// position error (open loop: from the start) is crossed at t = sqrt(100/a),
// before the 30 m/s speed limit (t = 30/a) when a < 18 m/s².
TEST(PlantLags, FlyawayIsDivergedAtTheLimitCrossing) {
  const QuadParams p = paper_params();
  const double a = 2.0;
  OpenLoopInputs<double> inputs(Vec4<double>(p.m * (p.g + a), 0, 0, 0));
  NoDisturbance<double> none;
  SimOptions opt;
  opt.duration = 20.0;
  const SimResult r = simulate(p, opt, Vec12<double>::Zero().eval(), inputs, none, [](const StepView<double>&) {});
  ASSERT_EQ(r.status, SimStatus::diverged);
  EXPECT_NE(r.reason.find("position error"), std::string::npos) << r.reason;
  EXPECT_NEAR(r.diverged_at, std::sqrt(100.0 / a), 1.5e-3);
  // and with a tighter speed limit the speed decides: t = v_max / a
  opt.max_speed = 5.0;
  const SimResult s = simulate(p, opt, Vec12<double>::Zero().eval(), inputs, none, [](const StepView<double>&) {});
  ASSERT_EQ(s.status, SimStatus::diverged);
  EXPECT_NE(s.reason.find("speed"), std::string::npos) << s.reason;
  EXPECT_NEAR(s.diverged_at, 5.0 / a, 1.5e-3);
}

// Ideal rotors apply a negative thrust as commanded; the run counts the steps.
TEST(PlantLags, NegativeThrustRequestsAreCounted) {
  const QuadParams p = paper_params();
  // For 100 steps a yaw torque that needs f2 = f4 = uz/4 − uψ/(4 K_τ) < 0:
  // uψ = 1.2·uz·K_τ gives f2 = f4 = −0.05 uz (yaw alone: no angle limit is reached).
  const double hover = p.m * p.g, k_tau = p.layout.yaw_per_thrust;
  OpenLoopInputs<double> inputs({0.0, 0.2, 0.3}, {Vec4<double>(hover, 0, 0, 0), Vec4<double>(hover, 0, 0, 1.2 * hover * k_tau),
                                                  Vec4<double>(hover, 0, 0, 0)});
  NoDisturbance<double> none;
  SimOptions opt;
  opt.duration = 0.5;
  QuadParams q = p;
  q.Jr = 0.0;
  const SimResult r = simulate(q, opt, Vec12<double>::Zero().eval(), inputs, none, [](const StepView<double>&) {});
  ASSERT_EQ(r.status, SimStatus::ok);
  EXPECT_EQ(r.negative_thrust_steps, 100);
  EXPECT_FALSE(r.saturated);  // ideal rotors are not clamped
}

}  // namespace
}  // namespace qcd
