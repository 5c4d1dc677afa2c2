#pragma once
/// The six-channel flight controller of SPEC §5: translational laws (z, x, y)
/// giving desired accelerations, the position loop, the attitude command
/// filter, and the attitude laws (φ, θ, ψ) with the nominal drift f that uses
/// the measured Ω̄.
#include <array>
#include <functional>
#include <optional>
#include <variant>

#include "core/controllers/command_filter.hpp"
#include "core/controllers/controller.hpp"
#include "core/controllers/pfoid_smc_bs.hpp"
#include "core/controllers/pid_smc.hpp"
#include "core/controllers/position_loop.hpp"
#include "core/controllers/smc_bs.hpp"
#include "core/euler_model.hpp"

namespace qcd {

/// The reference at one instant: position, velocity, acceleration (m, m/s,
/// m/s²) and yaw with its derivatives (rad, rad/s, rad/s²).
template <class T>
struct FlightReference {
  Vec3<T> pos = Vec3<T>::Zero(), vel = Vec3<T>::Zero(), acc = Vec3<T>::Zero();
  T psi = T(0), psi_dot = T(0), psi_ddot = T(0);
};

/// The controller of simulate(): call `command(ref, x, Ω̄)` once per control
/// period, in order; `telemetry()` then holds that step's channel signals.
/// `Op` is the fractional operator-with-rate type (FractionalOperatorWithRate);
/// `make_operator(order)` builds one for the current step size (order < 0:
/// integral): PFOID-SMC-BS asks for order −a (fed e) and b − 1 (fed ė).
template <class T, class Op>
class FlightController {
 public:
  using OperatorFactory = std::function<Op(const T& order)>;

  FlightController(const ControllerConfig<T>& config, double h, const OperatorFactory& make_operator)
      : cfg_(config), h_(h), beta_(channel_input_gains(config.nominal)),
        phi_filter_(config.filter_omega, h), theta_filter_(config.filter_omega, h) {
    for (int c = 0; c < kChannelCount; ++c) {
      const ChannelGains<T>& g = cfg_.gains[c];
      switch (cfg_.type) {
        case ControllerType::pfoid_smc_bs:
          laws_[c].emplace(std::in_place_index<0>, g, cfg_.switching, cfg_.boundary_layer, cfg_.reaching, h,
                           make_operator(T(-g.a)), make_operator(T(g.b - T(1.0))));
          break;
        case ControllerType::pid_smc:
          laws_[c].emplace(std::in_place_index<1>, g, cfg_.switching, cfg_.boundary_layer, h);
          break;
        case ControllerType::smc_bs:
          laws_[c].emplace(std::in_place_index<2>, g, cfg_.switching, cfg_.boundary_layer, h);
          break;
      }
    }
  }

  /// u = [uz, uφ, uθ, uψ] for the measured state x and net rotor speed Ω̄.
  Vec4<T> command(const FlightReference<T>& ref, const Vec12<T>& x, const T& omega_bar) {
    const QuadParamsTpl<T>& p = cfg_.nominal;
    // The anti-windup acts on the previous step's tilt command: a switch, or
    // in design runs (smooth_limits) the position loop's smooth gate.
    const bool smooth = cfg_.smooth_limits && cfg_.anti_windup;
    const bool hold_xy = cfg_.anti_windup && !smooth && tilt_limited_;
    // Translational channels (β = 1, f = 0): desired accelerations (SPEC §2, §5).
    const T az = run(kChZ, ref.pos(2), ref.vel(2), ref.acc(2), x(kZ), x(kZDot), T(0.0), false);
    const T ax = run(kChX, ref.pos(0), ref.vel(0), ref.acc(0), x(kX), x(kXDot), T(0.0), hold_xy, smooth);
    const T ay = run(kChY, ref.pos(1), ref.vel(1), ref.acc(1), x(kY), x(kYDot), T(0.0), hold_xy, smooth);
    const AttitudeCommand<T> att =
        position_loop(ax, ay, az, x(kPsi), x(kPhi), x(kTheta), p.m, p.g, cfg_.max_tilt, cfg_.smooth_limits,
                      cfg_.thrust_floor);
    tilt_limited_ = att.tilt_limited;
    gate_ = att.gate;
    const auto phi_ref = phi_filter_.step(att.phi_d);
    const auto theta_ref = theta_filter_.step(att.theta_d);
    const Vec3<T> f = rotational_drift(p, x, omega_bar);
    Vec4<T> u;
    u(kUz) = att.uz;
    u(kUPhi) = run(kChPhi, phi_ref.value, phi_ref.rate, phi_ref.accel, x(kPhi), x(kPhiDot), f(0), false);
    u(kUTheta) = run(kChTheta, theta_ref.value, theta_ref.rate, theta_ref.accel, x(kTheta), x(kThetaDot), f(1), false);
    u(kUPsi) = run(kChPsi, ref.psi, ref.psi_dot, ref.psi_ddot, x(kPsi), x(kPsiDot), f(2), false);
    return u;
  }

  const std::array<ChannelTelemetry<T>, kChannelCount>& telemetry() const { return telemetry_; }
  /// Whether the tilt limit clipped the last attitude command.
  bool tilt_limited() const { return tilt_limited_; }
  const ControllerConfig<T>& config() const { return cfg_; }

 private:
  T run(int c, const T& ref, const T& ref_rate, const T& ref_acc, const T& pos, const T& rate, const T& f, bool hold,
        bool gated = false) {
    ChannelInput<T> in;
    in.e = ref - pos;
    in.e_dot = ref_rate - rate;
    in.ref_acc = ref_acc;
    in.f = f;
    in.beta = beta_(c);
    in.hold = hold;
    in.gated = gated;
    if (gated) in.gate = gate_;
    const ChannelOutput<T> out = std::visit([&](auto& law) { return law.step(in); }, *laws_[c]);
    ChannelTelemetry<T>& tel = telemetry_[c];
    tel.ref = ref;
    tel.err = in.e;
    tel.s = out.s;
    tel.s_dot = out.s_dot;
    tel.u = out.u;
    return out.u;
  }

  using Law = std::variant<PfoidSmcBsChannel<T, Op>, PidSmcChannel<T>, SmcBsChannel<T>>;

  ControllerConfig<T> cfg_;
  double h_;
  Vec6<T> beta_;
  CommandFilter<T> phi_filter_, theta_filter_;
  std::array<std::optional<Law>, kChannelCount> laws_;
  std::array<ChannelTelemetry<T>, kChannelCount> telemetry_{};
  bool tilt_limited_ = false;
  T gate_ = T(1.0);
};

}  // namespace qcd
