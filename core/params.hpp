#pragma once
/// Vehicle parameters (SPEC §2) and the named vehicle sets with their sources.
#include <string>
#include <vector>

#include "core/rotors.hpp"

namespace qcd {

/// Physical parameters of one quadcopter, templated on the scalar so that
/// design can differentiate and verify can enclose with respect to them.
template <class T>
struct QuadParamsTpl {
  std::string name;    ///< e.g. "paper", "crazyflie2"
  std::string source;  ///< where the numbers come from
  T m = T(0);          ///< mass (kg)
  T g = T(9.81);       ///< gravity (m/s²)
  T l = T(0);          ///< arm length (m): the lever of uφ and uθ
  T Jxx = T(0), Jyy = T(0), Jzz = T(0);  ///< principal inertias (kg·m²)
  T Jr = T(0);         ///< rotor inertia (kg·m²), gyroscopic term
  T kf = T(0);         ///< thrust coefficient (N·s²)
  T km = T(0);         ///< yaw-moment coefficient (N·m·s²)
  RotorLayoutTpl<T> layout;
  ActuatorTpl<T> actuator;

  template <class U>
  QuadParamsTpl<U> cast() const {
    QuadParamsTpl<U> p;
    p.name = name;
    p.source = source;
    p.m = U(m); p.g = U(g); p.l = U(l);
    p.Jxx = U(Jxx); p.Jyy = U(Jyy); p.Jzz = U(Jzz);
    p.Jr = U(Jr); p.kf = U(kf); p.km = U(km);
    p.layout = layout.template cast<U>();
    p.actuator = actuator.template cast<U>();
    return p;
  }
};

using QuadParams = QuadParamsTpl<double>;

/// Checks physical sanity: positive mass, gravity, arm and inertias; the
/// triangle inequality of principal inertias (J_a + J_b ≥ J_c); nonnegative
/// Jr, km and lag; a thrust model that can lift; an invertible mixer.
/// Returns false with every problem found, joined, in *error.
bool is_valid(const QuadParams& p, std::string* error);

/// Seed Table 1 (SPEC §2, with km = 7.5e-7 per SPEC §9 item 4), "+" layout,
/// ideal rotors: the seed's speed-lag plant (thrust as commanded, T_s = 0.02 s, no motor lag).
QuadParams paper_params();
/// Bitcraze Crazyflie 2.x (X layout, `command` actuator).
QuadParams crazyflie2_params();
/// AscTec Hummingbird as modelled in ETH's RotorS simulator ("+" layout, quadratic rotors).
QuadParams hummingbird_params();

/// Names accepted by named_params(): "paper", "crazyflie2", "hummingbird".
std::vector<std::string> named_param_sets();
/// The named set; returns false when the name is unknown.
bool named_params(const std::string& name, QuadParams* out);

/// Re-derives the "+" layout from l and km/kf after l, kf or km changed.
void refresh_plus_layout(QuadParams* p);

}  // namespace qcd
