#pragma once
/// The lumped disturbance d_i of SPEC §8 — the part of channel i's
/// acceleration its controller does not cancel — written once on the core's
/// templates and evaluated on double (sampling), Dual (Ipopt's gradient and
/// Hessian), Interval and Dual<Interval> (branch-and-bound).
///
/// Derivation. Every channel obeys ξ̈_i = f_i(x, p) + β_i(x, p)·u_i + d_ext,i
/// (SPEC §2). The controller cancels f_i(x, p̂) + β_i(x, p̂)·u_i, computed with
/// the nominal parameters p̂ (the case's `vehicle`), so the rest is
///     d_i = d_ext,i + [f_i(x, p) + β_i(x, p)·u_i] − [f_i(x, p̂) + β_i(x, p̂)·u_i],
/// which is SPEC §8's d_ext + (f(x,p) − f(x,p̂)) + (β(p) − β(p̂))·u. The bracket
/// is channel i's row of core's euler_derivative (the simulator's own model)
/// with d = 0, evaluated at p and at p̂; the Deviation scalar
/// (verify/deviation.hpp) carries the two and their difference through one
/// call. Per channel this gives
///  - φ: ((Jyy−Jzz)/Jxx − ·̂)·θ̇ψ̇ + (Jr/Jxx − ·̂)·θ̇Ω̄ + (l/Jxx − ·̂)·uφ, and θ, ψ alike;
///  - z: cφcθ·uz·(1/m − 1/m̂) (g is not uncertain): the position loop's
///    uz = m̂·a_g/(cφcθ) (SPEC §5) makes the plant's z̈ + g = (m̂/m)·a_g, so the
///    remainder (m̂/m − 1)·a_g is this term with the thrust uz as the input;
///  - x, y: (cφsθcψ + sφsψ)·uz·(1/m − 1/m̂) and (cφsθsψ − sφcψ)·uz·(1/m − 1/m̂):
///    the attitude references make the thrust direction give m̂·(ax, ay), so
///    the plant gets (m̂/m)·(ax, ay). The lag of the attitude loop behind its
///    references is the cascade's coupling, not a parameter mismatch, and is
///    not part of d_i.
/// kf and km do not appear: the inputs are thrust and torques, and the
/// simulator's mixer inverts the plant's own rotor model.
///
/// d_ext,i (SPEC §3), each with its amplitude a coordinate of the box:
///  - periodic: s_en·external_disturbance(t, 1, φ_ext)_i + A_ae·aerodynamic_disturbance(t, 1, φ_ae)_i,
///    the phases coordinates too (fixed at 0, the seed's, unless the case
///    ranges them; over a horizon of at least one period, 12 s and π s, the
///    supremum does not depend on them);
///  - sensor noise: `noise` ∈ [0, A_sn] on every channel (the seed's rand);
///  - wind: the drag force c_w·(v_wind − v) of SPEC §3 as an acceleration, with
///    the gust speed `wind` ∈ [0, peak] a coordinate (the 1−cos gust passes
///    through every speed in between; core's gust_speed branches on t and is
///    no enclosure on an interval of t, so it is not used here) along the
///    horizontal direction ψ_w (default 45°, SPEC's +x+y):
///      x: c_w·(wind·cos ψ_w − ẋ)/m,  y: c_w·(wind·sin ψ_w − ẏ)/m,  z: −c_w·ż/m;
///    and the moment c_wm·(v_wind − v) on roll and pitch, taken as the moment
///    of that force acting c_wm/c_w above the centre of mass (r × F with
///    r = h·ẑ): φ: −c_wm·(wind·sin ψ_w − ẏ)/Jxx,  θ: +c_wm·(wind·cos ψ_w − ẋ)/Jyy,
///    ψ: none. The wind acts in full (the controller does not know it), with
///    the plant's m and J.
/// Dryden turbulence is not covered.
///
/// Coordinates (the box of (t, x, u, p) of SPEC §8, plus the amplitudes) are
/// numbered by BoundVar; a coordinate with lower == upper is a fixed value.
/// d_i is the sum of three terms on disjoint coordinates — periodic(t, s_en,
/// A_ae, phases), noise, and plant(wind, c_w, c_wm, states, inputs, Ω̄, m, J, l, Jr) —
/// so its supremum is the sum of the terms' suprema; the branch-and-bound
/// uses that.
#include <array>
#include <cmath>
#include <numbers>
#include <string_view>

#include "core/disturbances.hpp"
#include "core/euler_model.hpp"
#include "core/param_registry.hpp"
#include "core/params.hpp"
#include "core/state.hpp"
#include "verify/deviation.hpp"

namespace qcd::verify {

enum BoundVar : int {
  kVarT = 0,      ///< time (s), [0, horizon]
  kVarSEn,        ///< scale s_en of the external disturbance
  kVarAAe,        ///< amplitude A_ae of the aerodynamic disturbance
  kVarExtPhase,   ///< phase φ_ext (rad) of the external term's fundamental (core/disturbances.hpp)
  kVarAeroPhase,  ///< phase φ_ae (rad) of the aerodynamic term sin(2t + φ_ae)
  kVarNoise,      ///< the sensor-noise term itself, in [0, A_sn]
  kVarWind,       ///< gust speed (m/s), in [0, peak]
  kVarCw,         ///< drag coefficient c_w (N·s/m)
  kVarCwm,        ///< wind moment coefficient c_wm (N·s)
  kVarState0,     ///< the 12 states of SPEC §1 follow, in StateIndex order
  kVarInput0 = kVarState0 + kStateSize,  ///< u_z, u_phi, u_theta, u_psi
  kVarOmegaBar = kVarInput0 + kInputSize,  ///< net rotor speed Ω̄ (rad/s)
  kVarM,          ///< the plant's mass (kg)
  kVarJxx,
  kVarJyy,
  kVarJzz,
  kVarL,          ///< arm length (m)
  kVarJr,         ///< rotor inertia (kg·m²)
  kVarCount
};

/// The coordinate of state s (StateIndex) and of input u (InputIndex).
constexpr int state_var(int s) { return int(kVarState0) + s; }
constexpr int input_var(int u) { return int(kVarInput0) + u; }

/// Names of the coordinates, as case files and bounds.json spell them; the
/// vehicle's and the disturbance scales' from the registry
/// (core/param_registry.hpp). `noise` and `wind` are the terms' values,
/// which range over [0, A_sn] and [0, peak].
inline constexpr std::array<std::string_view, kVarCount> kVarNames = {
    "t", param_name(Param::s_en), param_name(Param::A_ae), param_name(Param::ext_phase),
    param_name(Param::aero_phase), "noise", param_name(Param::wind), "c_w", "c_wm",
    "phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot", "z", "z_dot", "x", "x_dot", "y", "y_dot",
    "u_z", "u_phi", "u_theta", "u_psi", "omega_bar", param_name(Param::m), param_name(Param::Jxx),
    param_name(Param::Jyy), param_name(Param::Jzz), param_name(Param::l), param_name(Param::Jr)};

/// The vehicle parameters a bound's box ranges over, and the coordinate of
/// each registry parameter that has one (−1 otherwise): A_sn is the upper
/// end of `noise`, the gust's peak that of `wind`.
inline constexpr std::array<Param, 6> kBoundVehicleParams = {Param::m,  Param::Jxx, Param::Jyy,
                                                             Param::Jzz, Param::l,  Param::Jr};
constexpr int bound_var(Param p) {
  switch (p) {
    case Param::m: return kVarM;
    case Param::Jxx: return kVarJxx;
    case Param::Jyy: return kVarJyy;
    case Param::Jzz: return kVarJzz;
    case Param::l: return kVarL;
    case Param::Jr: return kVarJr;
    case Param::s_en: return kVarSEn;
    case Param::A_ae: return kVarAAe;
    case Param::ext_phase: return kVarExtPhase;
    case Param::aero_phase: return kVarAeroPhase;
    case Param::A_sn: return kVarNoise;
    case Param::wind: return kVarWind;
    default: return -1;
  }
}

/// The three separable terms of d_i.
enum class LumpedTerm : int { periodic = 0, noise = 1, plant = 2 };
inline constexpr int kTermCount = 3;
/// Which term a coordinate belongs to.
inline constexpr LumpedTerm term_of(int var) {
  if (var == kVarT || var == kVarSEn || var == kVarAAe || var == kVarExtPhase || var == kVarAeroPhase)
    return LumpedTerm::periodic;
  if (var == kVarNoise) return LumpedTerm::noise;
  return LumpedTerm::plant;
}

/// What is fixed about the model: the nominal vehicle p̂ and the wind direction.
struct LumpedModel {
  QuadParams nominal;                          ///< p̂: what the controller uses
  double wind_direction = std::numbers::pi / 4;  ///< ψ_w (rad) from +x toward +y
};

template <class S>
using Coordinates = std::array<S, kVarCount>;

/// Periodic term of channel ch: s_en·external + A_ae·aerodynamic (SPEC §3).
template <class S>
S periodic_term(Channel ch, const Coordinates<S>& z) {
  const Vec6<S> ext = external_disturbance<S>(z[kVarT], 1.0, z[kVarExtPhase]);
  const Vec6<S> aero = aerodynamic_disturbance<S>(z[kVarT], 1.0, z[kVarAeroPhase]);
  return z[kVarSEn] * ext(ch) + z[kVarAAe] * aero(ch);
}

/// Sensor-noise term: the same value on every channel (SPEC §3).
template <class S>
S noise_term(Channel, const Coordinates<S>& z) {
  return z[kVarNoise];
}

/// Wind term of channel ch (header comment), with the plant's m and J.
template <class S>
S wind_term(const LumpedModel& model, Channel ch, const Coordinates<S>& z) {
  using std::cos;
  using std::sin;
  // cos and sin of the direction in S, so that intervals enclose them.
  const S wx = z[kVarWind] * cos(S(model.wind_direction));
  const S wy = z[kVarWind] * sin(S(model.wind_direction));
  const S vx = z[state_var(kXDot)], vy = z[state_var(kYDot)], vz = z[state_var(kZDot)];
  switch (ch) {
    case kChX: return z[kVarCw] * (wx - vx) / z[kVarM];
    case kChY: return z[kVarCw] * (wy - vy) / z[kVarM];
    case kChZ: return -(z[kVarCw] * vz) / z[kVarM];
    case kChPhi: return -(z[kVarCwm] * (wy - vy)) / z[kVarJxx];
    case kChTheta: return z[kVarCwm] * (wx - vx) / z[kVarJyy];
    default: return S(0.0);
  }
}

/// Model mismatch of channel ch: its row of euler_derivative at p minus at p̂
/// (header comment), through the Deviation scalar.
template <class S>
S mismatch_term(const LumpedModel& model, Channel ch, const Coordinates<S>& z) {
  using D = Deviation<S>;
  const QuadParams& n = model.nominal;
  QuadParamsTpl<D> p;  // only the fields the Euler model reads
  p.g = D(n.g);
  p.m = D::parameter(z[kVarM], n.m);
  p.Jxx = D::parameter(z[kVarJxx], n.Jxx);
  p.Jyy = D::parameter(z[kVarJyy], n.Jyy);
  p.Jzz = D::parameter(z[kVarJzz], n.Jzz);
  p.l = D::parameter(z[kVarL], n.l);
  p.Jr = D::parameter(z[kVarJr], n.Jr);
  Vec12<D> x;
  for (int i = 0; i < kStateSize; ++i) x(i) = D(z[state_var(i)]);
  Vec4<D> u;
  for (int i = 0; i < kInputSize; ++i) u(i) = D(z[input_var(i)]);
  const D omega_bar(z[kVarOmegaBar]);
  const Vec12<D> acc = euler_derivative<D, D>(p, x, u, omega_bar, Vec6<D>::Zero());
  return acc(kChannelState[ch] + 1).d;
}

/// Plant term: wind + mismatch.
template <class S>
S plant_term(const LumpedModel& model, Channel ch, const Coordinates<S>& z) {
  return wind_term(model, ch, z) + mismatch_term(model, ch, z);
}

/// One term of d_i.
template <class S>
S lumped_term(const LumpedModel& model, Channel ch, LumpedTerm term, const Coordinates<S>& z) {
  switch (term) {
    case LumpedTerm::periodic: return periodic_term(ch, z);
    case LumpedTerm::noise: return noise_term(ch, z);
    default: return plant_term(model, ch, z);
  }
}

/// d_i(z): the lumped disturbance of channel ch at coordinates z (m/s² for
/// x, y, z; rad/s² for φ, θ, ψ).
template <class S>
S lumped_disturbance(const LumpedModel& model, Channel ch, const Coordinates<S>& z) {
  return periodic_term(ch, z) + noise_term(ch, z) + plant_term(model, ch, z);
}

}  // namespace qcd::verify
