#pragma once
/// The one vocabulary of named quantities that a box, an identification, a
/// falsification or a report ranges over (ARCHITECTURE: "one vocabulary of
/// parameter names and one registry from name to where it lives"): for each
/// its name as the case files and outputs spell it, its unit, where it lives
/// (a vehicle, the disturbance options, or the identification's model terms)
/// and its physical sign constraint. The coordinate systems built on it
/// (verify's bound variables and box points, design's free parameters)
/// take their names and constraints from here.
#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "core/disturbance_model.hpp"
#include "core/params.hpp"

namespace qcd {

enum class Param : int {
  // vehicle (QuadParams)
  m, Jxx, Jyy, Jzz, l, Jr, kf, km, K_tau, c0, c1, c2, T_m, T_s,
  // scenario (DisturbanceOptions)
  s_en, A_ae, A_sn, wind, gust_start, ext_phase, aero_phase,
  // identification model terms (design/identify.hpp ModelTerms)
  tau_bx, tau_by, tau_bz, delay, thrust_scale,
};
inline constexpr int kParamTotal = int(Param::thrust_scale) + 1;

/// Where a parameter lives.
enum class ParamHome { vehicle, disturbances, model_term };
/// Its physical constraint: > 0, ≥ 0, or none.
enum class ParamSign { positive, nonnegative, any };

struct ParamInfo {
  Param id;
  std::string_view name;  ///< as case files, JSON and reports spell it
  std::string_view unit;  ///< SI; empty for dimensionless scales
  ParamHome home;
  ParamSign sign;
  std::string_view meaning;
};

inline constexpr std::array<ParamInfo, kParamTotal> kParamRegistry = {{
    {Param::m, "m", "kg", ParamHome::vehicle, ParamSign::positive, "mass"},
    {Param::Jxx, "Jxx", "kg·m²", ParamHome::vehicle, ParamSign::positive, "roll inertia"},
    {Param::Jyy, "Jyy", "kg·m²", ParamHome::vehicle, ParamSign::positive, "pitch inertia"},
    {Param::Jzz, "Jzz", "kg·m²", ParamHome::vehicle, ParamSign::positive, "yaw inertia"},
    {Param::l, "l", "m", ParamHome::vehicle, ParamSign::positive, "arm length"},
    {Param::Jr, "Jr", "kg·m²", ParamHome::vehicle, ParamSign::nonnegative, "rotor inertia"},
    {Param::kf, "kf", "N·s²", ParamHome::vehicle, ParamSign::nonnegative, "thrust coefficient"},
    {Param::km, "km", "N·m·s²", ParamHome::vehicle, ParamSign::nonnegative, "yaw-moment coefficient"},
    {Param::K_tau, "K_tau", "m", ParamHome::vehicle, ParamSign::any, "yaw torque per thrust"},
    {Param::c0, "c0", "N", ParamHome::vehicle, ParamSign::any, "thrust polynomial, constant"},
    {Param::c1, "c1", "N", ParamHome::vehicle, ParamSign::any, "thrust polynomial, linear"},
    {Param::c2, "c2", "N", ParamHome::vehicle, ParamSign::any, "thrust polynomial, quadratic"},
    {Param::T_m, "T_m", "s", ParamHome::vehicle, ParamSign::nonnegative, "motor lag"},
    {Param::T_s, "T_s", "s", ParamHome::vehicle, ParamSign::nonnegative, "rotor-speed lag"},
    {Param::s_en, "s_en", "", ParamHome::disturbances, ParamSign::nonnegative, "external disturbance scale"},
    {Param::A_ae, "A_ae", "", ParamHome::disturbances, ParamSign::nonnegative, "aerodynamic disturbance amplitude"},
    {Param::A_sn, "A_sn", "", ParamHome::disturbances, ParamSign::nonnegative, "sensor-noise amplitude"},
    {Param::wind, "wind", "m/s", ParamHome::disturbances, ParamSign::nonnegative, "gust peak speed"},
    {Param::gust_start, "gust_start", "s", ParamHome::disturbances, ParamSign::nonnegative, "gust start time"},
    {Param::ext_phase, "ext_phase", "rad", ParamHome::disturbances, ParamSign::any,
     "phase of the external disturbance's fundamental πt/6"},
    {Param::aero_phase, "aero_phase", "rad", ParamHome::disturbances, ParamSign::any,
     "phase of the aerodynamic disturbance sin(2t)"},
    {Param::tau_bx, "tau_bx", "N·m", ParamHome::model_term, ParamSign::any, "roll torque bias"},
    {Param::tau_by, "tau_by", "N·m", ParamHome::model_term, ParamSign::any, "pitch torque bias"},
    {Param::tau_bz, "tau_bz", "N·m", ParamHome::model_term, ParamSign::any, "yaw torque bias"},
    {Param::delay, "delay", "s", ParamHome::model_term, ParamSign::nonnegative, "command delay"},
    {Param::thrust_scale, "thrust_scale", "", ParamHome::model_term, ParamSign::positive,
     "thrust of this flight per thrust of the curve (battery state; per log)"},
}};

constexpr const ParamInfo& param_info(Param p) { return kParamRegistry[static_cast<std::size_t>(p)]; }
constexpr std::string_view param_name(Param p) { return param_info(p).name; }
constexpr std::string_view param_unit(Param p) { return param_info(p).unit; }

/// The parameter of a name; nullopt when the registry has none.
constexpr std::optional<Param> find_param(std::string_view name) {
  for (const ParamInfo& i : kParamRegistry)
    if (i.name == name) return i.id;
  return std::nullopt;
}

/// The comma-separated names of `list` (for error messages).
template <class List>
std::string param_names(const List& list) {
  std::string s;
  for (Param p : list) s += (s.empty() ? "" : ", ") + std::string(param_name(p));
  return s;
}

/// The value of a vehicle parameter (home vehicle); 0 for any other.
template <class T>
T vehicle_value(const QuadParamsTpl<T>& v, Param p) {
  switch (p) {
    case Param::m: return v.m;
    case Param::Jxx: return v.Jxx;
    case Param::Jyy: return v.Jyy;
    case Param::Jzz: return v.Jzz;
    case Param::l: return v.l;
    case Param::Jr: return v.Jr;
    case Param::kf: return v.kf;
    case Param::km: return v.km;
    case Param::K_tau: return v.layout.yaw_per_thrust;
    case Param::c0: return v.actuator.c0;
    case Param::c1: return v.actuator.c1;
    case Param::c2: return v.actuator.c2;
    case Param::T_m: return v.actuator.motor_lag;
    case Param::T_s: return v.actuator.speed_lag;
    default: return T(0);
  }
}

/// Sets a vehicle parameter (home vehicle; others are ignored). Only the
/// field: a "+" layout derived from l, kf and km is not refreshed here.
template <class T>
void set_vehicle_value(QuadParamsTpl<T>* v, Param p, const T& x) {
  switch (p) {
    case Param::m: v->m = x; break;
    case Param::Jxx: v->Jxx = x; break;
    case Param::Jyy: v->Jyy = x; break;
    case Param::Jzz: v->Jzz = x; break;
    case Param::l: v->l = x; break;
    case Param::Jr: v->Jr = x; break;
    case Param::kf: v->kf = x; break;
    case Param::km: v->km = x; break;
    case Param::K_tau: v->layout.yaw_per_thrust = x; break;
    case Param::c0: v->actuator.c0 = x; break;
    case Param::c1: v->actuator.c1 = x; break;
    case Param::c2: v->actuator.c2 = x; break;
    case Param::T_m: v->actuator.motor_lag = x; break;
    case Param::T_s: v->actuator.speed_lag = x; break;
    default: break;
  }
}

/// The value of a disturbance parameter (home disturbances); 0 for any other.
inline double disturbance_value(const DisturbanceOptions& d, Param p) {
  switch (p) {
    case Param::s_en: return d.external_scale;
    case Param::A_ae: return d.aero_amplitude;
    case Param::A_sn: return d.sensor_amplitude;
    case Param::wind: return d.gust.peak;
    case Param::gust_start: return d.gust.start;
    case Param::ext_phase: return d.external_phase;
    case Param::aero_phase: return d.aero_phase;
    default: return 0.0;
  }
}

/// Sets a disturbance parameter (home disturbances; others are ignored).
/// `wind` sets the gust's peak only when a gust is on (a case without one
/// has no wind for it to scale).
inline void set_disturbance_value(DisturbanceOptions* d, Param p, double x) {
  switch (p) {
    case Param::s_en: d->external_scale = x; break;
    case Param::A_ae: d->aero_amplitude = x; break;
    case Param::A_sn: d->sensor_amplitude = x; break;
    case Param::wind: if (d->gust.enabled) d->gust.peak = x; break;
    case Param::gust_start: d->gust.start = x; break;
    case Param::ext_phase: d->external_phase = x; break;
    case Param::aero_phase: d->aero_phase = x; break;
    default: break;
  }
}

/// The relative slack of the principal inertias' triangle inequalities
/// Jxx + Jyy ≥ Jzz, Jyy + Jzz ≥ Jxx, Jzz + Jxx ≥ Jyy (SPEC §8 physical
/// boxes): thin plates (J_a + J_b = J_c exactly) pass.
constexpr double inertia_triangle_slack(double jxx, double jyy, double jzz) { return 1e-9 * (jxx + jyy + jzz); }

/// How a set of vehicles meets a physical constraint: on all of it, on part of it, or nowhere.
enum class Feasibility { whole, partial, none };

/// How the triangle inequalities meet the box [lower, upper] of (Jxx, Jyy, Jzz).
constexpr Feasibility inertia_box_feasibility(const std::array<double, 3>& lower, const std::array<double, 3>& upper) {
  const double slack = inertia_triangle_slack(upper[0], upper[1], upper[2]);
  constexpr int kRows[3][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}};  // row r: J[r0] + J[r1] ≥ J[r2]
  bool whole = true;
  for (const auto& t : kRows) {
    const double best = upper[t[0]] + upper[t[1]] - lower[t[2]];   // the most any point has
    const double worst = lower[t[0]] + lower[t[1]] - upper[t[2]];  // the least
    if (best + slack < 0.0) return Feasibility::none;
    if (worst + slack < 0.0) whole = false;
  }
  return whole ? Feasibility::whole : Feasibility::partial;
}

/// Whether one vehicle's inertias satisfy the triangle inequalities.
constexpr bool physical_inertias(double jxx, double jyy, double jzz) {
  return inertia_box_feasibility({jxx, jyy, jzz}, {jxx, jyy, jzz}) != Feasibility::none;
}

}  // namespace qcd
