#pragma once
/// The closed-loop scenario runner: a plant (which may differ from the
/// controller's nominal vehicle), a FlightController, a reference, and
/// disturbances, stepped by simulate() (SPEC §2 integration, §5 control).
/// Templated on the scalar so design can differentiate through whole runs.
#include <algorithm>
#include <type_traits>
#include <vector>

#include "core/controllers/flight_controller.hpp"
#include "core/simulate.hpp"
#include "core/trajectories.hpp"

namespace qcd {

/// A trajectory sample (core/trajectories.hpp) as the controller's reference, in scalar T.
template <class T = double>
FlightReference<T> to_flight_reference(const Reference& r) {
  FlightReference<T> f;
  f.pos = r.pos.template cast<T>();
  f.vel = r.vel.template cast<T>();
  f.acc = r.acc.template cast<T>();
  f.psi = T(r.psi);
  f.psi_dot = T(r.psi_dot);
  f.psi_ddot = T(r.psi_ddot);
  return f;
}

/// What the observer of run_closed_loop sees at each control instant.
template <class T>
struct ClosedLoopView {
  const StepView<T>& step;                                     ///< plant state, rotors, command
  const std::array<ChannelTelemetry<T>, kChannelCount>& channels;  ///< this step's channel signals
  const Vec12<T>& measured;                                    ///< the state the controller saw
};

namespace detail {
template <class D, class X>
concept Measures = requires(D& d, const X& x) { { d.measure(x) }; };
}  // namespace detail

/// Runs one closed-loop scenario.
///  - plant: the simulated vehicle; config.nominal is the controller's model;
///  - make_operator: builds the fractional operators (order < 0: integral)
///    for step dt_ctrl, used only by PFOID-SMC-BS;
///  - reference: `FlightReference<T> reference(double t)`;
///  - disturbance: simulate()'s disturbance interface; when it also has
///    `Vec12<T> measure(const Vec12<T>&)`, the controller sees measure(x)
///    (measurement noise); Ω̄ is measured exactly (SPEC §2);
///  - observe(const ClosedLoopView<T>&) at every control instant.
template <class T, class Op, class Reference, class Disturbance, class Observer, class P>
SimResult run_closed_loop(const QuadParamsTpl<P>& plant, const ControllerConfig<T>& config,
                          const typename FlightController<T, Op>::OperatorFactory& make_operator,
                          const Reference& reference, Disturbance& disturbance, const SimOptions& opt,
                          const Vec12<T>& x0, Observer&& observe) {
  FlightController<T, Op> controller(config, opt.dt_ctrl, make_operator);
  Vec12<T> measured = x0;
  struct Adapter {
    FlightController<T, Op>& c;
    const Reference& ref;
    Disturbance& dist;
    Vec12<T>& measured;
    Vec3<double> last_ref = Vec3<double>::Zero();
    Vec4<T> command(double t, const Vec12<T>& x, const T& omega_bar) {
      if constexpr (detail::Measures<Disturbance, Vec12<T>>) {
        measured = dist.measure(x);
      } else {
        measured = x;
      }
      const FlightReference<T> r = ref(t);
      for (int i = 0; i < 3; ++i) last_ref(i) = value_of(r.pos(i));
      return c.command(r, measured, omega_bar);
    }
    /// For simulate()'s position-error limit (SPEC §10).
    Vec3<double> reference_position() const { return last_ref; }
  } adapter{controller, reference, disturbance, measured};
  return simulate(plant, opt, x0, adapter, disturbance, [&](const StepView<T>& s) {
    observe(ClosedLoopView<T>{s, controller.telemetry(), measured});
  });
}

/// The default operator factory: FractionalOperatorWithRate<T> with the
/// config's options, step h, and the SOE horizon set to the run's length.
template <class T>
typename FlightController<T, FractionalOperatorWithRate<T>>::OperatorFactory fractional_factory(
    const FractionalOptions& options, double h, long steps) {
  FractionalOptions o = options;
  o.horizon = std::max<long>(steps + 1, 16);
  return [o, h](const T& order) { return FractionalOperatorWithRate<T>(order, h, o); };
}

/// run_closed_loop with the default fractional operators.
template <class T, class Reference, class Disturbance, class Observer, class P>
SimResult run_closed_loop(const QuadParamsTpl<P>& plant, const ControllerConfig<T>& config, const Reference& reference,
                          Disturbance& disturbance, const SimOptions& opt, const Vec12<T>& x0, Observer&& observe) {
  return run_closed_loop<T, FractionalOperatorWithRate<T>>(plant, config,
                                                           fractional_factory<T>(config.fractional, opt.dt_ctrl, opt.steps()),
                                                           reference, disturbance, opt, x0,
                                                           std::forward<Observer>(observe));
}

/// Every recorded signal of a double run, one entry per control instant
/// (SPEC §10 trajectory.csv columns).
struct ClosedLoopRecord {
  std::vector<double> t;
  std::vector<Vec12<double>> state;
  std::vector<Vec4<double>> inputs;  ///< applied u = [uz, uφ, uθ, uψ] (from the rotors)
  std::vector<Vec4<double>> speeds;  ///< Ω_i (rad/s)
  std::vector<Vec4<double>> command; ///< the controller's u before mixing
  std::array<std::vector<double>, kChannelCount> ref, err, s, s_dot, u;  ///< per Channel

  void reserve(std::size_t n);
  void add(const ClosedLoopView<double>& v);
  std::size_t size() const { return t.size(); }
};

inline void ClosedLoopRecord::reserve(std::size_t n) {
  t.reserve(n); state.reserve(n); inputs.reserve(n); speeds.reserve(n); command.reserve(n);
  for (int c = 0; c < kChannelCount; ++c) {
    ref[c].reserve(n); err[c].reserve(n); s[c].reserve(n); s_dot[c].reserve(n); u[c].reserve(n);
  }
}

inline void ClosedLoopRecord::add(const ClosedLoopView<double>& v) {
  t.push_back(v.step.t);
  state.push_back(v.step.state.head<12>());
  inputs.push_back(v.step.rotors.inputs);
  speeds.push_back(v.step.rotors.speeds);
  command.push_back(v.step.command);
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelTelemetry<double>& ch = v.channels[c];
    ref[c].push_back(ch.ref); err[c].push_back(ch.err); s[c].push_back(ch.s);
    s_dot[c].push_back(ch.s_dot); u[c].push_back(ch.u);
  }
}

}  // namespace qcd
