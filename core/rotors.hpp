#pragma once
/// Rotor layouts, actuator models, mixing and its inverse, and the two lags
/// of SPEC §2 (the speed lag of `ideal` rotors and the motor lag of physical
/// ones). One code path serves the seed's Euler model and the rigid-body model.
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include <Eigen/LU>

#include "core/scalar.hpp"
#include "core/state.hpp"

namespace qcd {

/// How a rotor's actuator state becomes thrust (SPEC §2).
///  - ideal:     thrust applied unclamped. Without a motor lag (the seed's
///               plant) the thrust is the command itself and the actuator
///               state is the rotor speed Ω (rad/s) that enters Ω̄, lagged by
///               the speed lag T_s; with a motor lag T_m > 0 the state is the
///               lagged rotor thrust f (N) and Ω = sqrt(f/kf).
///  - quadratic: the state is the rotor speed Ω (rad/s), f = kf·Ω², Ω clamped
///               to [0, Ωmax], lagged by the motor lag.
///  - command:   the state is the lagged normalised command ω ∈ [0, 1],
///               f = c0 + c1·ω + c2·ω² (logged vehicles, e.g. the Crazyflie),
///               lagged by the motor lag.
enum class ActuatorKind { ideal, quadratic, command };

std::string_view to_string(ActuatorKind kind);
/// Parses "ideal" | "quadratic" | "command"; returns false for anything else.
bool parse_actuator_kind(std::string_view text, ActuatorKind* kind);

template <class T>
struct RotorTpl {
  Vec3<T> position = Vec3<T>::Zero();  ///< r_i in the body frame (m), body z up
  int spin = 1;                        ///< +1 clockwise seen from above (reaction torque +z), −1 otherwise
};

template <class T>
struct ActuatorTpl {
  ActuatorKind kind = ActuatorKind::ideal;
  /// T_m (s): the motor lag, each rotor's thrust follows its command through a
  /// first-order lag (and Ω̄ comes from the lagged speeds); 0 = none. For
  /// `quadratic` and `command` 0 means instantaneous.
  T motor_lag = T(0);
  /// T_s (s): the speed lag of `ideal` rotors without a motor lag: thrust and
  /// torques act as commanded, only the rotor speeds that enter Ω̄ lag; 0 =
  /// instantaneous. Not used by the other kinds, nor by `ideal` with T_m > 0.
  T speed_lag = T(0.02);
  T kf = T(0);                ///< thrust coefficient (N·s²), quadratic and ideal (for Ω)
  T omega_max = T(0);         ///< maximum rotor speed (rad/s); for `command`, the speed at ω = 1
  T c0 = T(0), c1 = T(0), c2 = T(0);  ///< thrust polynomial of `command` (N)

  /// Whether the thrust itself lags (motor lag) rather than the commanded
  /// thrust acting at once (the speed-lag plant of `ideal` rotors).
  bool thrust_lagged() const { return kind != ActuatorKind::ideal || value_of(motor_lag) > 0.0; }
  /// The time constant the actuator state follows its set point with.
  const T& lag() const { return thrust_lagged() ? motor_lag : speed_lag; }

  template <class U>
  ActuatorTpl<U> cast() const {
    return {kind, U(motor_lag), U(speed_lag), U(kf), U(omega_max), U(c0), U(c1), U(c2)};
  }
};

template <class T>
struct RotorLayoutTpl {
  std::array<RotorTpl<T>, 4> rotors{};
  T yaw_per_thrust = T(0);  ///< K_τ (m): τz = K_τ Σ dir_i f_i

  template <class U>
  RotorLayoutTpl<U> cast() const {
    RotorLayoutTpl<U> out;
    for (int i = 0; i < 4; ++i) {
      out.rotors[i].position = rotors[i].position.template cast<U>();
      out.rotors[i].spin = rotors[i].spin;
    }
    out.yaw_per_thrust = U(yaw_per_thrust);
    return out;
  }
};

/// The seed's "+" layout (SPEC §2): rotor 1 on +x, 2 on +y, 3 on −x, 4 on −y;
/// rotors 1 and 3 spin clockwise; K_τ = km/kf.
template <class T>
RotorLayoutTpl<T> plus_layout(const T& arm, const T& yaw_per_thrust) {
  RotorLayoutTpl<T> layout;
  layout.rotors[0].position << arm, T(0), T(0);
  layout.rotors[1].position << T(0), arm, T(0);
  layout.rotors[2].position << -arm, T(0), T(0);
  layout.rotors[3].position << T(0), -arm, T(0);
  layout.rotors[0].spin = +1;
  layout.rotors[1].spin = -1;
  layout.rotors[2].spin = +1;
  layout.rotors[3].spin = -1;
  layout.yaw_per_thrust = yaw_per_thrust;
  return layout;
}

/// Matrix A with [uz, τx, τy, τz]ᵀ = A·f for per-rotor thrusts f (N):
/// uz = Σ f_i, (τx, τy) = Σ r_i × f_i ẑ, τz = K_τ Σ dir_i f_i.
template <class T>
Mat4<T> wrench_matrix(const RotorLayoutTpl<T>& layout) {
  Mat4<T> a;
  for (int i = 0; i < 4; ++i) {
    const auto& r = layout.rotors[i];
    a(0, i) = T(1);
    a(1, i) = r.position(1);
    a(2, i) = -r.position(0);
    a(3, i) = layout.yaw_per_thrust * T(double(r.spin));
  }
  return a;
}

/// The Euler model's inputs from a body wrench: uφ = τx/l, uθ = τy/l (SPEC §1).
template <class T>
Vec4<T> inputs_from_wrench(const Vec4<T>& wrench, const T& arm) {
  return Vec4<T>(wrench(0), wrench(1) / arm, wrench(2) / arm, wrench(3));
}
template <class T, class P>
Vec4<T> wrench_from_inputs(const Vec4<T>& u, const P& arm) {
  return Vec4<T>(u(0), u(1) * arm, u(2) * arm, u(3));
}

/// Per-rotor thrust (N) from the state of a thrust-lagged actuator
/// (thrust_lagged(); the speed-lag plant's thrust is its set point, see
/// plant.hpp's rotor_output).
template <class P, class T>
Vec4<T> rotor_thrusts(const ActuatorTpl<P>& act, const Vec4<T>& state) {
  Vec4<T> f;
  for (int i = 0; i < 4; ++i) {
    const T& a = state(i);
    switch (act.kind) {
      case ActuatorKind::ideal: f(i) = a; break;
      case ActuatorKind::quadratic: f(i) = act.kf * a * a; break;
      case ActuatorKind::command: f(i) = act.c0 + act.c1 * a + act.c2 * a * a; break;
    }
  }
  return f;
}

/// Rotor speeds Ω_i (rad/s) from the actuator state: for `ideal` with a motor
/// lag the speed that gives the lagged thrust, sqrt(max(f/kf, 0)); for the
/// speed-lag plant the state itself; for `command`, ω·Ωmax.
template <class P, class T>
Vec4<T> rotor_speeds(const ActuatorTpl<P>& act, const Vec4<T>& state) {
  if (!act.thrust_lagged()) return state;
  Vec4<T> omega = Vec4<T>::Zero();
  for (int i = 0; i < 4; ++i) {
    switch (act.kind) {
      case ActuatorKind::ideal: omega(i) = sqrt_nonneg(T(state(i) / act.kf)); break;
      case ActuatorKind::quadratic: omega(i) = state(i); break;
      case ActuatorKind::command: omega(i) = state(i) * act.omega_max; break;
    }
  }
  return omega;
}

/// What the actuator state follows: the set point itself, or for the
/// speed-lag plant the speeds that give the commanded thrusts, sqrt(max(f/kf, 0)).
template <class P, class T>
Vec4<T> lag_target(const ActuatorTpl<P>& act, const Vec4<T>& set_point) {
  if (act.thrust_lagged()) return set_point;
  Vec4<T> omega;
  for (int i = 0; i < 4; ++i) omega(i) = sqrt_nonneg(T(set_point(i) / act.kf));
  return omega;
}

/// Ω̄ = Σ dir_i Ω_i (SPEC §2; Ω1 − Ω2 + Ω3 − Ω4 for the "+" layout).
template <class P, class T>
T net_rotor_speed(const RotorLayoutTpl<P>& layout, const Vec4<T>& omega) {
  T sum = T(0);
  for (int i = 0; i < 4; ++i) sum += T(double(layout.rotors[i].spin)) * omega(i);
  return sum;
}

/// Result of mapping a wrench command to actuator commands.
template <class T>
struct ActuatorCommand {
  Vec4<T> state;           ///< the actuator-state set point (thrust, speed or command)
  bool saturated = false;  ///< some rotor hit 0 or its maximum
};

/// Inverse mixing: wrench → per-rotor thrust f = A⁻¹ w → actuator set point,
/// clamped to the actuator's range (unclamped for `ideal`).
template <class P, class T>
ActuatorCommand<T> actuator_command(const RotorLayoutTpl<P>& layout, const ActuatorTpl<P>& act,
                                    const Vec4<T>& wrench) {
  // 4×4: closed-form cofactor inverse in Eigen, in the parameters' scalar
  // (for a Jet state with double parameters, not in Jet arithmetic).
  const Mat4<P> inverse = wrench_matrix(layout).inverse();
  const Vec4<T> f = inverse.template cast<T>() * wrench;
  ActuatorCommand<T> out;
  for (int i = 0; i < 4; ++i) {
    switch (act.kind) {
      case ActuatorKind::ideal:
        out.state(i) = f(i);
        break;
      case ActuatorKind::quadratic: {
        const T omega_sq = f(i) / act.kf;
        const T omega_sq_max = T(act.omega_max * act.omega_max);
        if (value_of(omega_sq) < 0.0 || value_of(omega_sq) > value_of(omega_sq_max)) out.saturated = true;
        out.state(i) = sqrt_nonneg(clamp(omega_sq, T(0), omega_sq_max));
        break;
      }
      case ActuatorKind::command: {
        // Solve c0 + c1 ω + c2 ω² = f for ω ≥ 0, then clamp to [0, 1].
        T omega;
        if (value_of(act.c2) != 0.0) {
          const T disc = act.c1 * act.c1 - T(4) * act.c2 * (act.c0 - f(i));
          omega = (sqrt_nonneg(disc) - act.c1) / (T(2) * act.c2);
        } else {
          omega = (f(i) - act.c0) / act.c1;
        }
        if (value_of(omega) < 0.0 || value_of(omega) > 1.0) out.saturated = true;
        out.state(i) = clamp(omega, T(0), T(1));
        break;
      }
    }
  }
  return out;
}

/// The first-order lag of SPEC §2, d/dt state = (target − state)/lag(): the
/// motor lag of the thrust, or the speed lag of `ideal` rotors' Ω.
/// With lag() = 0 the caller sets the state to the target instead.
template <class P, class T>
Vec4<T> actuator_rate(const ActuatorTpl<P>& act, const Vec4<T>& state, const Vec4<T>& set_point) {
  return (lag_target(act, set_point) - state) / act.lag();
}

}  // namespace qcd
