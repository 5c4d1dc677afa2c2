// Dynamics, rotors and the RK4 simulator against closed forms (issue 2).
#include <gtest/gtest.h>

#include <cmath>

#include "core/open_loop.hpp"
#include "core/params.hpp"
#include "core/rigid_body_model.hpp"
#include "core/simulate.hpp"

namespace qcd {
namespace {

const Vec6<double> kNoDisturbance = Vec6<double>::Zero();
const Vec3<double> kZero3 = Vec3<double>::Zero();

struct Recorder {
  std::vector<double> t;
  std::vector<PlantVec<double>> x;
  void operator()(const StepView<double>& s) {
    t.push_back(s.t);
    x.push_back(s.state);
  }
};

SimResult run_constant(const QuadParams& p, const Vec4<double>& u, double duration, double dt, int substeps,
                       const Vec12<double>& x0, Recorder* rec) {
  SimOptions opt;
  opt.duration = duration;
  opt.dt_ctrl = dt;
  opt.substeps = substeps;
  OpenLoopInputs<double> inputs(u);
  NoDisturbance<double> none;
  return simulate(p, opt, x0, inputs, none, *rec);
}

TEST(Dynamics, HoverStaysAtRest) {
  const QuadParams p = paper_params();
  Recorder rec;
  const SimResult r = run_constant(p, Vec4<double>(p.m * p.g, 0, 0, 0), 10.0, 1e-3, 1, Vec12<double>::Zero(), &rec);
  ASSERT_EQ(r.status, SimStatus::ok);
  for (const auto& x : rec.x)
    for (int i = 0; i < 12; ++i) ASSERT_NEAR(x(i), 0.0, 1e-12) << "state " << kStateNames[i];
}

TEST(Dynamics, FreeFallIsExactUnderRk4) {
  const QuadParams p = paper_params();
  Recorder rec;
  run_constant(p, Vec4<double>::Zero(), 3.0, 1e-2, 1, Vec12<double>::Zero(), &rec);
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const double t = rec.t[k];
    // RK4 integrates a quadratic exactly; only rounding remains.
    ASSERT_NEAR(rec.x[k](kZ), -0.5 * p.g * t * t, 1e-12 * (1 + t * t)) << "t = " << t;
    ASSERT_NEAR(rec.x[k](kZDot), -p.g * t, 1e-12 * (1 + t));
  }
}

TEST(Dynamics, ConstantRollTorqueGivesParabola) {
  QuadParams p = paper_params();
  p.Jr = 0.0;  // no gyroscopic coupling, so the other axes stay at rest
  const double u_phi = 0.01;
  Recorder rec;
  run_constant(p, Vec4<double>(p.m * p.g, u_phi, 0, 0), 1.0, 1e-3, 1, Vec12<double>::Zero(), &rec);
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const double t = rec.t[k];
    ASSERT_NEAR(rec.x[k](kPhi), 0.5 * (p.l * u_phi / p.Jxx) * t * t, 1e-12);
    // Zero up to the rounding of the inverse mixer (~1e-15 rad/s here).
    ASSERT_NEAR(rec.x[k](kThetaDot), 0.0, 1e-14);
    ASSERT_NEAR(rec.x[k](kPsiDot), 0.0, 1e-14);
  }
}

TEST(Dynamics, GyroscopicTermMatchesSpec) {
  const QuadParams p = paper_params();
  Vec12<double> x = Vec12<double>::Zero();
  x(kThetaDot) = 0.7;
  x(kPsiDot) = -0.3;
  x(kPhiDot) = 0.2;
  const double omega_bar = 45.0;
  const Vec4<double> u(10.0, 0.05, -0.02, 0.001);
  const Vec12<double> dx = euler_derivative(p, x, u, omega_bar, kNoDisturbance);
  // SPEC §2 with the paper's numbers, written out by hand.
  const double phi_dd = ((0.0119 - 0.0223) / 0.0119) * 0.7 * -0.3 + (8.5e-4 / 0.0119) * 0.7 * 45.0 + (0.23 / 0.0119) * 0.05;
  const double theta_dd = ((0.0223 - 0.0119) / 0.0119) * 0.2 * -0.3 - (8.5e-4 / 0.0119) * 0.2 * 45.0 + (0.23 / 0.0119) * -0.02;
  EXPECT_NEAR(dx(kPhiDot), phi_dd, 1e-12);
  EXPECT_NEAR(dx(kThetaDot), theta_dd, 1e-12);
  // Sign: θ̇ > 0 and Ω̄ > 0 push the roll acceleration up by Jr θ̇ Ω̄ / Jxx.
  Vec12<double> x0 = x;
  const double without = euler_derivative(p, x0, u, 0.0, kNoDisturbance)(kPhiDot);
  EXPECT_NEAR(dx(kPhiDot) - without, (8.5e-4 / 0.0119) * 0.7 * 45.0, 1e-12);

  // The same through the rotor path: speeds (Ω1..Ω4) give Ω̄ = Ω1 − Ω2 + Ω3 − Ω4.
  QuadParams q = p;
  q.actuator.kind = ActuatorKind::quadratic;
  const Vec4<double> speeds(600.0, 590.0, 620.0, 585.0);
  const RotorOutput<double> out = rotor_output(q, speeds, speeds);
  EXPECT_DOUBLE_EQ(out.omega_bar, 600.0 - 590.0 + 620.0 - 585.0);
}

TEST(Dynamics, Rk4IsFourthOrder) {
  QuadParams p = paper_params();
  p.actuator.speed_lag = 0.0;  // no lag at all (paper: no motor lag)
  Vec12<double> x0 = Vec12<double>::Zero();
  x0(kPhiDot) = 1.5;
  x0(kThetaDot) = -1.0;
  x0(kPsiDot) = 2.0;
  x0(kPhi) = 0.2;
  const Vec4<double> u(p.m * p.g * 1.1, 0.02, -0.03, 0.002);
  auto final_state = [&](int substeps) {
    Recorder rec;
    run_constant(p, u, 2.0, 0.05, substeps, x0, &rec);
    return rec.x.back();
  };
  const PlantVec<double> reference = final_state(256);
  const double e1 = (final_state(1) - reference).head<12>().norm();
  const double e2 = (final_state(2) - reference).head<12>().norm();
  const double e4 = (final_state(4) - reference).head<12>().norm();
  EXPECT_NEAR(e1 / e2, 16.0, 2.0);
  EXPECT_NEAR(e2 / e4, 16.0, 2.0);
}

TEST(Dynamics, DivergenceIsReportedWithTime) {
  QuadParams p = paper_params();
  p.Jr = 0.0;
  Recorder rec;
  // Constant roll torque: φ = ½ a t² reaches π/2 at t = sqrt(π / a).
  const double u_phi = 0.1, a = p.l * u_phi / p.Jxx;
  const SimResult r = run_constant(p, Vec4<double>(p.m * p.g, u_phi, 0, 0), 5.0, 1e-3, 1, Vec12<double>::Zero(), &rec);
  ASSERT_EQ(r.status, SimStatus::diverged);
  EXPECT_EQ(r.reason, "|phi| reached pi/2");
  EXPECT_NEAR(r.diverged_at, std::sqrt(M_PI / a), 1.5e-3);
}

TEST(Rotors, InverseMixingRoundTrips) {
  for (const QuadParams& base : {paper_params(), hummingbird_params(), crazyflie2_params()}) {
    QuadParams p = base;
    const double hover = p.m * p.g;
    const Vec4<double> u(hover * 1.05, 0.01 * hover, -0.02 * hover, 1e-3 * hover * p.l);
    const Vec4<double> wrench = wrench_from_inputs(u, p.l);
    const ActuatorCommand<double> cmd = actuator_command(p.layout, p.actuator, wrench);
    EXPECT_FALSE(cmd.saturated) << p.name;
    const RotorOutput<double> out = rotor_output(p, lag_target(p.actuator, cmd.state), cmd.state);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(out.inputs(i), u(i), 1e-12 * hover) << p.name << " input " << i;
  }
}

TEST(Rotors, ClampingIsFlagged) {
  QuadParams p = hummingbird_params();
  const double f_max = p.kf * p.actuator.omega_max * p.actuator.omega_max;
  // More thrust than four rotors at Ωmax can give.
  const ActuatorCommand<double> high =
      actuator_command(p.layout, p.actuator, Vec4<double>(5.0 * f_max, 0, 0, 0));
  EXPECT_TRUE(high.saturated);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(high.state(i), p.actuator.omega_max);
  // A roll moment that needs negative thrust on one rotor.
  const ActuatorCommand<double> neg =
      actuator_command(p.layout, p.actuator, Vec4<double>(0.1, 1.0, 0, 0));
  EXPECT_TRUE(neg.saturated);
  EXPECT_DOUBLE_EQ(neg.state(3), 0.0);
  // Ideal rotors are never clamped.
  const QuadParams q = paper_params();
  EXPECT_FALSE(actuator_command(q.layout, q.actuator, Vec4<double>(0.1, 1.0, 0, 0)).saturated);
}

TEST(Rotors, PlusLayoutMatchesSpecMixing) {
  // SPEC §2: uφ = kf(Ω2² − Ω4²), uθ = kf(Ω3² − Ω1²), uψ = km(Ω1² − Ω2² + Ω3² − Ω4²).
  QuadParams p = paper_params();
  p.actuator.kind = ActuatorKind::quadratic;
  const Vec4<double> w(600, 610, 590, 605);
  const RotorOutput<double> out = rotor_output(p, w, w);
  const double s1 = w(0) * w(0), s2 = w(1) * w(1), s3 = w(2) * w(2), s4 = w(3) * w(3);
  EXPECT_NEAR(out.inputs(kUz), p.kf * (s1 + s2 + s3 + s4), 1e-12);
  EXPECT_NEAR(out.inputs(kUPhi), p.kf * (s2 - s4), 1e-12);
  EXPECT_NEAR(out.inputs(kUTheta), p.kf * (s3 - s1), 1e-12);
  EXPECT_NEAR(out.inputs(kUPsi), p.km * (s1 - s2 + s3 - s4), 1e-14);
}

TEST(Models, EulerAndRigidBodyAgreeAtHover) {
  // At zero roll and pitch, Euler rates are body rates, so both models give
  // the same accelerations from the same rotor output.
  for (const QuadParams& p : {paper_params(), hummingbird_params(), crazyflie2_params()}) {
    Vec12<double> x = Vec12<double>::Zero();
    x(kPsi) = 0.4;
    x(kPhiDot) = 0.3;
    x(kThetaDot) = -0.2;
    x(kPsiDot) = 0.5;
    x(kXDot) = 1.0;
    const Vec4<double> u(p.m * p.g * 1.02, 0.003 * p.m * p.g, -0.002 * p.m * p.g, 1e-4);
    const ActuatorCommand<double> cmd = actuator_command(p.layout, p.actuator, wrench_from_inputs(u, p.l));
    const RotorOutput<double> rotors = rotor_output(p, lag_target(p.actuator, cmd.state), cmd.state);
    const Vec12<double> de = euler_derivative(p, x, rotors.inputs, rotors.omega_bar, kNoDisturbance);
    const RigidVec<double> s = rigid_from_euler(x);
    const RigidVec<double> ds = rigid_body_derivative(p, s, rotors, kZero3, kZero3);
    EXPECT_NEAR(ds(kRbVel + 0), de(kXDot), 1e-12) << p.name;
    EXPECT_NEAR(ds(kRbVel + 1), de(kYDot), 1e-12) << p.name;
    EXPECT_NEAR(ds(kRbVel + 2), de(kZDot), 1e-12) << p.name;
    // At φ = θ = 0 body rates equal Euler rates, so the body-rate dynamics
    // and the seed's Euler accelerations are the same expressions.
    const double scale = 1.0 + std::abs(de(kPhiDot)) + std::abs(de(kThetaDot));
    EXPECT_NEAR(ds(kRbRate + 0), de(kPhiDot), 1e-12 * scale) << p.name;
    EXPECT_NEAR(ds(kRbRate + 1), de(kThetaDot), 1e-12 * scale) << p.name;
    EXPECT_NEAR(ds(kRbRate + 2), de(kPsiDot), 1e-12 * scale) << p.name;
  }
}

TEST(Params, NamedSetsAreValidAndBadOnesAreNot) {
  for (const auto& name : named_param_sets()) {
    QuadParams p;
    ASSERT_TRUE(named_params(name, &p));
    std::string error;
    EXPECT_TRUE(is_valid(p, &error)) << name << ": " << error;
  }
  QuadParams p = paper_params();
  p.m = -1.0;
  std::string error;
  EXPECT_FALSE(is_valid(p, &error));
  EXPECT_NE(error.find("m must be a positive"), std::string::npos) << error;
  p = paper_params();
  p.Jzz = 0.05;  // > Jxx + Jyy: no rigid body has these principal moments
  EXPECT_FALSE(is_valid(p, &error));
  EXPECT_NE(error.find("Jxx + Jyy >= Jzz"), std::string::npos) << error;
}

}  // namespace
}  // namespace qcd
