#pragma once
/// The common controller interface of SPEC §5: per-channel gains, the
/// switching function and its boundary layer, the controller family, and the
/// configuration of the whole six-channel flight controller. Everything is
/// templated on the scalar T (double, ceres::Jet) so that gains, fractional
/// orders and the nominal parameters can be differentiated through a run.
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include "core/fractional/fractional_operator.hpp"
#include "core/params.hpp"
#include "core/scalar.hpp"
#include "core/state.hpp"

namespace qcd {

/// Which law of SPEC §5 every channel runs.
enum class ControllerType { pfoid_smc_bs, pid_smc, smc_bs };
/// sign(·) or a boundary layer of width Φ: sat(·/Φ), tanh(·/Φ) (SPEC §5).
enum class Switching { sign, sat, tanh };
/// PFOID-SMC-BS reaching law: the seed's filtered second-order form, or the
/// project's first-order form on σ itself (SPEC §5).
enum class Reaching { second_order, first_order };

std::string_view to_string(ControllerType type);
std::string_view to_string(Switching sw);
std::string_view to_string(Reaching r);
/// Parse "pfoid_smc_bs" | "pid_smc" | "smc_bs"; false for anything else.
bool parse_controller_type(std::string_view text, ControllerType* out);
/// Parse "sign" | "sat" | "tanh".
bool parse_switching(std::string_view text, Switching* out);
/// Parse "second_order" | "first_order".
bool parse_reaching(std::string_view text, Reaching* out);
/// The seed's table names: PFOIDSMCBS, PIDSMC, SMCBS (SPEC §10).
std::string_view seed_name(ControllerType type);

/// Gains of one channel (SPEC §5). Units follow the channel: e in rad or m.
/// Not every law uses every gain: SMC-BS uses λ, k, η; PID-SMC kp, ki, kd, λ, k;
/// PFOID-SMC-BS all of them.
template <class T>
struct ChannelGains {
  T kp = T(0), ki = T(0), kd = T(1);  ///< PID(-like) surface gains
  T kf = T(0);                        ///< fractional-derivative gain of D^b e (default kd)
  T lambda = T(0);                    ///< λ of the switching term λ·s
  T k = T(0);                         ///< switching gain k of k·sign(·)
  T gamma = T(1);                     ///< γ of the filter ṡ = −γ s + σ
  T eta = T(1);                       ///< η of the backstepping error ε = ė + η e
  T a = T(0.8);                       ///< order of the fractional integral I^a
  T b = T(0.65);                      ///< order of the Caputo derivative D^b

  template <class U>
  ChannelGains<U> cast() const {
    return {U(kp), U(ki), U(kd), U(kf), U(lambda), U(k), U(gamma), U(eta), U(a), U(b)};
  }
};

/// The switching function sign(x), sat(x/Φ) or tanh(x/Φ).
template <class T>
T switching_function(Switching sw, const T& x, const T& phi) {
  using std::tanh;
  switch (sw) {
    case Switching::sign: {
      const double v = value_of(x);
      return v > 0.0 ? T(1.0) : (v < 0.0 ? T(-1.0) : T(0.0));
    }
    case Switching::sat: return clamp(T(x / phi), T(-1.0), T(1.0));
    case Switching::tanh: return tanh(x / phi);
  }
  return T(0.0);
}

/// The whole flight controller: six channel laws, the position loop and the
/// command filter (SPEC §5). `nominal` is the vehicle the controller believes
/// in (its f, β and mass); the plant may differ (the ±20 % mass cases).
template <class T>
struct ControllerConfig {
  ControllerType type = ControllerType::pfoid_smc_bs;
  std::array<ChannelGains<T>, kChannelCount> gains{};  ///< indexed by Channel (φ, θ, ψ, z, x, y)
  Switching switching = Switching::sign;
  T boundary_layer = T(0.1);      ///< Φ, used by sat and tanh
  Reaching reaching = Reaching::second_order;
  FractionalOptions fractional;   ///< the operators of PFOID-SMC-BS (default SOE); horizon set per run
  double max_tilt = 35.0 * 3.14159265358979323846 / 180.0;  ///< rad, limit on φd and θd
  /// The position loop's thrust floor as a fraction of g: a_g = max(az + g, thrust_floor·g) (SPEC §5).
  double thrust_floor = 0.1;
  bool anti_windup = true;        ///< conditional anti-windup of x and y (SPEC §5)
  /// Design runs (SPEC §5: "design runs use a smooth one"): the tilt limit is
  /// a smooth saturation and the anti-windup a smooth gate instead of a clip
  /// and a switch, so that a cost sampled along the run is differentiable in
  /// the gains. Off in every evaluated run.
  bool smooth_limits = false;
  double filter_omega = 50.0;     ///< ωn (rad/s) of the attitude command filter (ζ = 1)
  QuadParamsTpl<T> nominal;       ///< the controller's model of the vehicle

  template <class U>
  ControllerConfig<U> cast() const {
    ControllerConfig<U> c;
    c.type = type;
    for (int i = 0; i < kChannelCount; ++i) c.gains[i] = gains[i].template cast<U>();
    c.switching = switching;
    c.boundary_layer = U(boundary_layer);
    c.reaching = reaching;
    c.fractional = fractional;
    c.max_tilt = max_tilt;
    c.thrust_floor = thrust_floor;
    c.anti_windup = anti_windup;
    c.smooth_limits = smooth_limits;
    c.filter_omega = filter_omega;
    c.nominal = nominal.template cast<U>();
    return c;
  }
};

/// Seed Table 2 (cases/paper/table2_gains.csv) with η = γ = 1, a = 0.8,
/// b = 0.65 and kf = kd (SPEC §5); for the paper vehicle.
ControllerConfig<double> seed_controller_config(ControllerType type);

/// The per-step quantities of one channel the closed loop records (SPEC §10
/// columns c_ref, c_err, c_s, c_s_dot) plus the law's output.
template <class T>
struct ChannelTelemetry {
  T ref = T(0);    ///< ξd
  T err = T(0);    ///< e = ξd − ξ
  T s = T(0);      ///< the sliding variable (PFOID: the filter state s; PID-SMC: σ; SMC-BS: s = ε)
  T s_dot = T(0);  ///< its rate (PFOID: ṡ = −γs + σ; first-order laws: backward difference)
  T u = T(0);      ///< the channel law's output (φ, θ, ψ: uφ, uθ, uψ; z, x, y: desired acceleration)
};

/// Warning text of SPEC §5 when a boundary layer is too thin for dt_ctrl
/// (Φ < 2·kd·β·k·dt_ctrl) for some channel; empty when none is.
/// β of each channel comes from the nominal vehicle.
std::string boundary_layer_warning(const ControllerConfig<double>& config, double dt_ctrl);

}  // namespace qcd
