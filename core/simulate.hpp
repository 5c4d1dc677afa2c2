#pragma once
/// The simulation loop (SPEC §2 "Integration"): a controller sampled every
/// dt_ctrl with zero-order hold, `substeps` RK4 steps of the plant per control
/// period, divergence reported as a result.
#include <atomic>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <numbers>
#include <string>
#include <type_traits>

#include "core/integrate.hpp"
#include "core/plant.hpp"

namespace qcd {

struct SimOptions {
  double duration = 10.0;  ///< s
  double dt_ctrl = 1e-3;   ///< controller period (s)
  int substeps = 1;        ///< RK4 steps per control period
  /// SPEC §10 `limits`: a run whose position error |p − p_ref| (open loop:
  /// |p − p(0)|) or speed |v| exceeds these is `diverged` (a flyaway).
  double max_position_error = 50.0;  ///< m
  double max_speed = 30.0;           ///< m/s
  /// Polled every 64 control periods: once true, the run stops where it is
  /// (SimResult::interrupted) — Ctrl-C inside a long run (issue 19). A
  /// caller that passes it must treat an interrupted run as no result.
  const std::atomic<bool>* interrupt = nullptr;

  /// Number of control periods in the run.
  long steps() const { return std::lround(duration / dt_ctrl); }
  bool is_valid(std::string* error) const;
};

enum class SimStatus { ok, diverged };

struct SimResult {
  SimStatus status = SimStatus::ok;
  double diverged_at = 0.0;  ///< s, when status == diverged
  std::string reason;        ///< why it diverged ("non-finite state", "|theta| reached pi/2", …)
  bool saturated = false;    ///< some rotor command was clamped during the run
  long steps = 0;            ///< control periods completed
  bool interrupted = false;  ///< stopped by SimOptions::interrupt before its end (status stays ok)
  /// Control steps at which `ideal` rotors were asked for a negative thrust
  /// (applied as commanded: the seed's plant has no actuator limits).
  long negative_thrust_steps = 0;
};

/// What the observer sees at each control instant t_k (before the step).
template <class T>
struct StepView {
  double t;
  const PlantVec<T>& state;
  const RotorOutput<T>& rotors;  ///< produced by the actuator state at t_k
  const Vec4<T>& command;        ///< the controller's u at t_k (before mixing and clamping)
};

/// Why a state counts as diverged (SPEC §2, §10); empty when it has not.
/// `reference` is the position the run should be at (closed loop: the
/// reference; open loop: where it started).
template <class T>
std::string divergence_reason(const PlantVec<T>& state, const Vec3<double>& reference, const SimOptions& opt) {
  for (int i = 0; i < state.size(); ++i)
    if (!std::isfinite(value_of(state(i)))) return "non-finite state";
  constexpr double half_pi = std::numbers::pi / 2.0;
  if (std::abs(value_of(state(kPhi))) >= half_pi) return "|phi| reached pi/2";
  if (std::abs(value_of(state(kTheta))) >= half_pi) return "|theta| reached pi/2";
  const Vec3<double> p(value_of(state(kX)), value_of(state(kY)), value_of(state(kZ)));
  const Vec3<double> v(value_of(state(kXDot)), value_of(state(kYDot)), value_of(state(kZDot)));
  char buf[96];
  if (const double e = (p - reference).norm(); e > opt.max_position_error) {
    std::snprintf(buf, sizeof buf, "position error %.4g m beyond the limit %.4g m", e, opt.max_position_error);
    return buf;
  }
  if (const double speed = v.norm(); speed > opt.max_speed) {
    std::snprintf(buf, sizeof buf, "speed %.4g m/s beyond the limit %.4g m/s", speed, opt.max_speed);
    return buf;
  }
  return {};
}

namespace detail {
/// A controller that follows a reference says where it should be:
/// `Vec3<double> reference_position() const`, the position of its last reference.
template <class C>
concept HasReferencePosition = requires(const C& c) { { c.reference_position() } -> std::convertible_to<Vec3<double>>; };
}  // namespace detail

/// Runs the closed (or open) loop. The vehicle's scalar P may be the state's
/// T or plain double beside a Jet state (synthesis differentiates the gains,
/// not the vehicle: a double times a Jet is half the work of a Jet times one).
///  - controller: `Vec4<T> command(double t, const Vec12<T>& x, const T& omega_bar)`,
///    the inputs u = [uz, uφ, uθ, uψ] to hold over the next control period;
///  - disturbance: `Vec6<T> operator()(double t, const PlantVec<T>& state)`
///    (accelerations, SPEC §3), evaluated at every RK stage, and
///    `void begin_period(double t)` called once per control period (per-step
///    random draws happen there);
///  - observe: called at every control instant t_0 … t_N with a StepView.
/// The actuators start at the first command (the vehicle starts in trim).
template <class P, class T, class Controller, class Disturbance, class Observer>
SimResult simulate(const QuadParamsTpl<P>& p, const SimOptions& opt, const Vec12<T>& x0, Controller& controller,
                   Disturbance& disturbance, Observer&& observe) {
  SimResult result;
  PlantVec<T> state;
  state.template head<12>() = x0;
  state.template tail<4>().setZero();
  const bool lagged = value_of(p.actuator.lag()) > 0.0;
  const bool ideal = p.actuator.kind == ActuatorKind::ideal;
  const Vec3<double> start(value_of(x0(kX)), value_of(x0(kY)), value_of(x0(kZ)));
  const long n = opt.steps();
  const double h = opt.dt_ctrl / opt.substeps;
  for (long k = 0;; ++k) {
    const double t = k * opt.dt_ctrl;
    // The controller measures Ω̄ from the rotor speeds as they are at t_k.
    const Vec4<T> a = state.template tail<4>();
    const T omega_bar = net_rotor_speed(p.layout, rotor_speeds(p.actuator, a));
    const Vec12<T> x = state.template head<12>();
    const Vec4<T> u = controller.command(t, x, omega_bar);
    const ActuatorCommand<T> cmd = actuator_command(p.layout, p.actuator, wrench_from_inputs(u, p.l));
    result.saturated = result.saturated || cmd.saturated;
    if (ideal && (value_of(cmd.state(0)) < 0.0 || value_of(cmd.state(1)) < 0.0 || value_of(cmd.state(2)) < 0.0 ||
                  value_of(cmd.state(3)) < 0.0))
      ++result.negative_thrust_steps;
    const ActuatorHold<T> hold = hold_actuator(p.actuator, cmd.state);
    if (!lagged || k == 0) state.template tail<4>() = hold.target;
    // What acts over [t_k, t_k+1): the actuator state and the new set point.
    const RotorOutput<T> rotors = rotor_output(p, Vec4<T>(state.template tail<4>()), cmd.state);
    observe(StepView<T>{t, state, rotors, u});
    if (k == n) break;
    if (opt.interrupt && (k & 63) == 0 && opt.interrupt->load(std::memory_order_relaxed)) {
      result.interrupted = true;
      result.steps = k;
      return result;
    }
    disturbance.begin_period(t);
    const auto f = [&](double tau, const PlantVec<T>& s) {
      return plant_derivative(p, s, hold, disturbance(tau, s));
    };
    for (int j = 0; j < opt.substeps; ++j) {
      state = rk4_step(f, t + j * h, state, h);
    }
    Vec3<double> reference = start;
    if constexpr (detail::HasReferencePosition<Controller>) reference = controller.reference_position();
    const std::string why = divergence_reason(state, reference, opt);
    if (!why.empty()) {
      result.status = SimStatus::diverged;
      result.diverged_at = (k + 1) * opt.dt_ctrl;
      result.reason = why;
      result.steps = k + 1;
      return result;
    }
    result.steps = k + 1;
  }
  return result;
}

}  // namespace qcd
