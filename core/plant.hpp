#pragma once
/// The simulated plant: the Euler model of SPEC §2 driven through the rotor
/// and actuator code of rotors.hpp, with the actuator states appended. Which
/// lag it has is the vehicle's: `ideal` rotors without a motor lag are the
/// seed's speed-lag plant (thrust as commanded, Ω̄ from speeds lagged by
/// T_s); a motor lag T_m > 0 (or a `quadratic`/`command` actuator) lags the
/// thrust itself.
#include "core/euler_model.hpp"

namespace qcd {

/// Plant state: the 12 states of SPEC §1 followed by the 4 actuator states
/// (lagged rotor thrust, speed or command, per ActuatorKind and lag).
template <class T> using PlantVec = Eigen::Matrix<T, 16, 1>;

/// What the rotors produce from an actuator state.
template <class T>
struct RotorOutput {
  Vec4<T> thrusts;  ///< per-rotor thrust (N)
  Vec4<T> speeds;   ///< Ω_i (rad/s)
  Vec4<T> inputs;   ///< u = [uz, uφ, uθ, uψ] applied to the body
  T omega_bar;      ///< Ω̄ = Σ dir_i Ω_i
};

/// The rotors' thrust, speeds, body inputs and Ω̄ from the actuator state and
/// the held actuator set point (actuator_command's state): the thrust is the
/// set point on the speed-lag plant and follows the state otherwise.
template <class P, class T>
RotorOutput<T> rotor_output(const QuadParamsTpl<P>& p, const Vec4<T>& actuator_state, const Vec4<T>& set_point) {
  RotorOutput<T> out;
  out.thrusts = p.actuator.thrust_lagged() ? rotor_thrusts(p.actuator, actuator_state) : set_point;
  out.speeds = rotor_speeds(p.actuator, actuator_state);
  // wrench_matrix(layout)·f written out: this runs at every RK stage.
  T uz(0), tau_x(0), tau_y(0), tau_z(0);
  for (int i = 0; i < 4; ++i) {
    const auto& r = p.layout.rotors[i];
    uz += out.thrusts(i);
    tau_x += r.position(1) * out.thrusts(i);
    tau_y -= r.position(0) * out.thrusts(i);
    tau_z += T(double(r.spin)) * out.thrusts(i);
  }
  out.inputs = Vec4<T>(uz, tau_x / p.l, tau_y / p.l, p.layout.yaw_per_thrust * tau_z);
  out.omega_bar = net_rotor_speed(p.layout, out.speeds);
  return out;
}

/// The actuator input held over one control period (zero-order hold): the
/// set point from actuator_command and, computed once per period, the value
/// the actuator state follows (lag_target: the set point, or the speed-lag
/// plant's speeds sqrt(f/kf)).
template <class T>
struct ActuatorHold {
  Vec4<T> set_point;
  Vec4<T> target;
};

template <class P, class T>
ActuatorHold<T> hold_actuator(const ActuatorTpl<P>& act, const Vec4<T>& set_point) {
  return {set_point, lag_target(act, set_point)};
}

/// d/dt of the plant state with the actuator input held (zero-order hold)
/// and disturbance accelerations d (SPEC §3 order φ, θ, ψ, z, x, y).
/// With a zero lag the actuator states do not move here; the simulator sets
/// them to their target at each control step.
template <class P, class T>
PlantVec<T> plant_derivative(const QuadParamsTpl<P>& p, const PlantVec<T>& state, const ActuatorHold<T>& held,
                             const Vec6<T>& d) {
  const Vec12<T> x = state.template head<12>();
  const Vec4<T> a = state.template tail<4>();
  const RotorOutput<T> rotors = rotor_output(p, a, held.set_point);
  PlantVec<T> dstate;
  dstate.template head<12>() = euler_derivative(p, x, rotors.inputs, rotors.omega_bar, d);
  if (value_of(p.actuator.lag()) > 0.0) {
    dstate.template tail<4>() = (held.target - a) / p.actuator.lag();
  } else {
    dstate.template tail<4>().setZero();
  }
  return dstate;
}

}  // namespace qcd
