#include "core/params.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/LU>

#include "core/param_registry.hpp"

namespace qcd {

std::string_view to_string(ActuatorKind kind) {
  switch (kind) {
    case ActuatorKind::ideal: return "ideal";
    case ActuatorKind::quadratic: return "quadratic";
    case ActuatorKind::command: return "command";
  }
  return "?";
}

bool parse_actuator_kind(std::string_view text, ActuatorKind* kind) {
  if (text == "ideal") { *kind = ActuatorKind::ideal; return true; }
  if (text == "quadratic") { *kind = ActuatorKind::quadratic; return true; }
  if (text == "command") { *kind = ActuatorKind::command; return true; }
  return false;
}

bool is_valid(const QuadParams& p, std::string* error) {
  std::ostringstream msg;
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) msg << (msg.tellp() > 0 ? "; " : "") << what;
  };
  auto positive = [&](double v, const char* name) {
    check(std::isfinite(v) && v > 0.0, std::string(name) + " must be a positive finite number, got " + std::to_string(v));
  };
  auto nonneg = [&](double v, const char* name) {
    check(std::isfinite(v) && v >= 0.0, std::string(name) + " must be finite and >= 0, got " + std::to_string(v));
  };
  positive(p.m, "m");
  positive(p.g, "g");
  positive(p.l, "l");
  positive(p.Jxx, "Jxx");
  positive(p.Jyy, "Jyy");
  positive(p.Jzz, "Jzz");
  nonneg(p.Jr, "Jr");
  nonneg(p.km, "km");
  nonneg(p.actuator.motor_lag, "motor lag T_m");
  nonneg(p.actuator.speed_lag, "speed lag T_s");
  if (p.Jxx > 0 && p.Jyy > 0 && p.Jzz > 0) {
    // Principal moments of any rigid body satisfy the triangle inequality;
    // a small relative slack admits thin plates (J_a + J_b = J_c exactly).
    const double slack = inertia_triangle_slack(p.Jxx, p.Jyy, p.Jzz);
    check(p.Jxx + p.Jyy + slack >= p.Jzz, "inertias violate Jxx + Jyy >= Jzz");
    check(p.Jyy + p.Jzz + slack >= p.Jxx, "inertias violate Jyy + Jzz >= Jxx");
    check(p.Jzz + p.Jxx + slack >= p.Jyy, "inertias violate Jzz + Jxx >= Jyy");
  }
  switch (p.actuator.kind) {
    case ActuatorKind::ideal:
      positive(p.kf, "kf");
      break;
    case ActuatorKind::quadratic:
      positive(p.kf, "kf");
      positive(p.actuator.omega_max, "omega_max");
      if (p.kf > 0 && p.actuator.omega_max > 0)
        check(4.0 * p.kf * p.actuator.omega_max * p.actuator.omega_max > p.m * p.g,
              "the rotors cannot lift the vehicle: 4 kf omega_max^2 <= m g");
      break;
    case ActuatorKind::command: {
      const double full = p.actuator.c0 + p.actuator.c1 + p.actuator.c2;
      check(std::isfinite(full) && 4.0 * full > p.m * p.g,
            "the thrust polynomial cannot lift the vehicle: 4 (c0 + c1 + c2) <= m g");
      positive(p.actuator.omega_max, "omega_max");
      break;
    }
  }
  const Eigen::FullPivLU<Eigen::Matrix4d> mixer(wrench_matrix(p.layout));
  check(p.layout.yaw_per_thrust > 0.0 && mixer.rank() == 4,
        "the rotor layout is singular (K_tau must be > 0 and the rotors must allow independent roll, pitch and yaw)");
  if (msg.tellp() > 0) {
    if (error) *error = msg.str();
    return false;
  }
  return true;
}

void refresh_plus_layout(QuadParams* p) {
  p->layout = plus_layout(p->l, p->km / p->kf);
  p->actuator.kf = p->kf;
}

QuadParams paper_params() {
  QuadParams p;
  p.name = "paper";
  p.source =
      "Seed paper Table 1 (Kumar & Dewan); km = 7.5e-7 N m s^2 reading the printed 7.5e-5 with "
      "Bouabdallah's OS4 pair (SPEC section 9 item 4); omega_max is this project's choice";
  p.m = 1.12;
  p.g = 9.8;
  p.l = 0.23;
  p.Jxx = 0.0119;
  p.Jyy = 0.0119;
  p.Jzz = 0.0223;
  p.Jr = 8.5e-4;
  p.kf = 7.73213e-6;
  p.km = 7.5e-7;
  p.actuator.kind = ActuatorKind::ideal;
  p.actuator.speed_lag = 0.02;  // the seed's plant: thrust as commanded, Ω̄ from lagged speeds
  p.actuator.motor_lag = 0.0;
  p.actuator.omega_max = 1200.0;  // hover needs 596 rad/s; not given by the seed
  refresh_plus_layout(&p);
  return p;
}

QuadParams crazyflie2_params() {
  QuadParams p;
  p.name = "crazyflie2";
  p.source =
      "Bitcraze crazyflie-firmware f61da11d: CF_MASS 0.027 kg, ARM_LENGTH 0.046 m (0.0325 m per "
      "axis, X layout), pwmToThrust a = 0.091492681, b = 0.067673604 (N per motor, command 0..1), "
      "thrustToTorque 0.005964552 m; inertias from Foerster, 'System Identification of the "
      "Crazyflie 2.0 Nano Quadrocopter', ETH 2015 (Ixx 1.395e-5, Iyy 1.436e-5, Izz 2.173e-5); "
      "kf, km from the same thesis converted to rad/s (3.16e-10 N/rpm^2, 7.94e-12 N m/rpm^2); "
      "Jr and T_m are estimates (45 mm propeller; lag not identified), replace them with "
      "`qcd identify`";
  p.m = 0.027;
  p.g = 9.81;
  p.l = 0.046;
  p.Jxx = 1.395e-5;
  p.Jyy = 1.436e-5;
  p.Jzz = 2.173e-5;
  p.Jr = 5e-8;
  const double rpm_to_rads_sq = (60.0 / (2.0 * M_PI)) * (60.0 / (2.0 * M_PI));
  p.kf = 3.16e-10 * rpm_to_rads_sq;
  p.km = 7.94e-12 * rpm_to_rads_sq;
  p.actuator.kind = ActuatorKind::command;
  p.actuator.motor_lag = 0.02;
  p.actuator.speed_lag = 0.0;  // not used by `command`
  p.actuator.kf = p.kf;
  p.actuator.omega_max = 21702.0 * 2.0 * M_PI / 60.0;  // max rotor speed (rpm → rad/s)
  p.actuator.c0 = 0.0;
  p.actuator.c1 = 0.067673604;
  p.actuator.c2 = 0.091492681;
  // FLU body frame, m1 front-right ... m4 front-left; m1 and m3 react with
  // −z torque (counter-clockwise), m2 and m4 with +z (data README).
  const double a = 0.046 / std::sqrt(2.0);
  p.layout.rotors[0].position << a, -a, 0.0;
  p.layout.rotors[1].position << -a, -a, 0.0;
  p.layout.rotors[2].position << -a, a, 0.0;
  p.layout.rotors[3].position << a, a, 0.0;
  p.layout.rotors[0].spin = -1;
  p.layout.rotors[1].spin = +1;
  p.layout.rotors[2].spin = -1;
  p.layout.rotors[3].spin = +1;
  p.layout.yaw_per_thrust = 0.005964552;
  return p;
}

QuadParams hummingbird_params() {
  QuadParams p;
  p.name = "hummingbird";
  p.source =
      "AscTec Hummingbird in ETH-ASL rotors_simulator (rotors_description/urdf/hummingbird.xacro): "
      "body mass 0.68 kg + 4 rotors of 0.009 kg, arm_length 0.17 m, body inertia 0.007/0.007/0.012 "
      "kg m^2, motor_constant 8.54858e-6 kg m, moment_constant 0.016 m, max_rot_velocity 838 rad/s, "
      "time_constant_up 0.0125 s; Jr from the xacro's rotor box (0.009 kg, 0.2 m)";
  p.m = 0.68 + 4 * 0.009;
  p.g = 9.81;
  p.l = 0.17;
  p.Jxx = 0.007;
  p.Jyy = 0.007;
  p.Jzz = 0.012;
  p.Jr = 0.009 * (0.2 * 0.2 + 0.005 * 0.005) / 12.0;
  p.kf = 8.54858e-6;
  p.km = 0.016 * 8.54858e-6;
  p.actuator.kind = ActuatorKind::quadratic;
  p.actuator.motor_lag = 0.0125;
  p.actuator.speed_lag = 0.0;  // not used by `quadratic`
  p.actuator.omega_max = 838.0;
  refresh_plus_layout(&p);
  // RotorS: front and back rotors turn counter-clockwise, left and right clockwise.
  p.layout.rotors[0].spin = -1;
  p.layout.rotors[1].spin = +1;
  p.layout.rotors[2].spin = -1;
  p.layout.rotors[3].spin = +1;
  return p;
}

std::vector<std::string> named_param_sets() { return {"paper", "crazyflie2", "hummingbird"}; }

bool named_params(const std::string& name, QuadParams* out) {
  if (name == "paper") { *out = paper_params(); return true; }
  if (name == "crazyflie2") { *out = crazyflie2_params(); return true; }
  if (name == "hummingbird") { *out = hummingbird_params(); return true; }
  return false;
}

}  // namespace qcd
