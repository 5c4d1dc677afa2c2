// The free parameters of an identification: names, options checks, start
// values, scales and bounds.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "design/identify/internal.hpp"

namespace qcd::design {

namespace {

constexpr IdentParam kAllParams[] = {IdentParam::T_m, IdentParam::c0,  IdentParam::c1,  IdentParam::c2,
                                     IdentParam::K_tau, IdentParam::Jxx, IdentParam::Jyy, IdentParam::Jzz,
                                     IdentParam::Jr,  IdentParam::m,   IdentParam::tau_bx, IdentParam::tau_by,
                                     IdentParam::tau_bz, IdentParam::delay, IdentParam::thrust_scale};

}  // namespace

bool parse_param(std::string_view text, IdentParam* out) {
  for (IdentParam p : kAllParams)
    if (param_name(p) == text) { *out = p; return true; }
  return false;
}

std::string param_names_list() {
  std::string s;
  for (IdentParam p : kAllParams) s += (s.empty() ? "" : ", ") + std::string(param_name(p));
  return s;
}

std::string_view to_string(LinearSolver s) {
  return s == LinearSolver::sparse_schur ? "sparse_schur" : "sparse_normal_cholesky";
}

bool IdentificationOptions::is_valid(std::string* error) const {
  std::ostringstream msg;
  auto check = [&](bool ok, const std::string& what) { if (!ok) msg << (msg.tellp() > 0 ? "; " : "") << what; };
  check(vehicle.actuator.kind == ActuatorKind::command, "the vehicle's actuator must be of kind 'command'");
  {
    // What one segment sees: the shared parameters and its own log's terms.
    int shared = 0, most = 0;
    for (const auto& f : free) shared += f.log < 0;
    for (const auto& f : free) {
      int own = 0;
      for (const auto& g : free) own += g.log >= 0 && g.log == f.log;
      most = std::max(most, own);
    }
    check(shared + most <= kMaxIdentifiedParameters,
          "at most " + std::to_string(kMaxIdentifiedParameters) + " free parameters (shared plus one log's own)");
  }
  for (std::size_t i = 0; i < free.size(); ++i) {
    const FreeParameter& f = free[i];
    const std::string name(param_name(f.id));
    for (std::size_t j = 0; j < i; ++j)
      if (free[j].id == f.id)
        check(free[j].log >= 0 && f.log >= 0 && free[j].log != f.log,
              "parameter " + name + (free[j].log < 0 || f.log < 0 ? " is freed both shared and per log" : " is freed twice"));
    check(f.log >= -1, name + ": log index must be >= 0 (or -1: shared)");
    if (f.log >= 0) check(is_model_term(f.id), name + ": only model terms (torque bias, delay, thrust scale) can be per log; vehicle parameters are shared");
    const double x0 = std::isnan(f.initial) ? get_param(vehicle, terms, f.id) : f.initial;
    check(std::isfinite(x0), name + ": initial value must be finite");
    if (f.id == IdentParam::delay) check(x0 >= 0.0, "delay: initial value must be >= 0");
    check(f.lower < f.upper, name + ": lower bound must be below the upper bound");
    check(x0 >= f.lower && x0 <= f.upper, name + ": initial value " + std::to_string(x0) + " outside its bounds");
    check(f.prior_std >= 0.0 && std::isfinite(f.prior_std), name + ": prior std must be finite and >= 0");
    if (f.prior_std > 0.0) check(std::isfinite(f.prior_mean), name + ": a prior needs a finite mean");
  }
  bool tm_free = false;
  for (const auto& f : free) tm_free = tm_free || f.id == IdentParam::T_m;
  check(tm_free || vehicle.actuator.motor_lag > 0.0, "the rotor lag T_m must be > 0 (or free)");
  for (std::size_t w = 0; w < windows.size(); ++w)
    check(windows[w].first < windows[w].second, "window " + std::to_string(w + 1) + " must have t0 < t1");
  check(segment_length > 0.0 && std::isfinite(segment_length), "segment_length must be > 0");
  check(gap_factor > 1.0, "gap_factor must be > 1");
  check(min_segment_samples >= 2, "min_segment_samples must be >= 2");
  check(loss_scale > 0.0, "loss scale must be > 0");
  check(max_iterations >= 0, "max_iterations must be >= 0");
  check(num_threads >= 1, "num_threads must be >= 1");
  check(terms.torque_bias.allFinite(), "the torque bias must be finite");
  check(std::isfinite(terms.delay) && terms.delay >= 0.0, "the command delay must be finite and >= 0");
  check(first_stage_iterations >= 1, "first_stage_iterations must be >= 1");
  check(rank_tolerance > 0.0 && rank_tolerance < 1.0, "rank_tolerance must lie in (0, 1)");
  for (int i = 0; i < 4; ++i)
    check(std::isnan(noise_sigma(i)) || noise_sigma(i) > 0.0, "a given noise sigma must be > 0");
  if (msg.tellp() > 0) {
    if (error) *error = msg.str();
    return false;
  }
  return true;
}

namespace identify_detail {

/// The vehicle and model terms with the free parameters at their start values.
static std::pair<QuadParams, ModelTerms> start_point(const IdentificationOptions& opt) {
  std::pair<QuadParams, ModelTerms> s{opt.vehicle, opt.terms};
  for (const auto& f : opt.free)
    if (!std::isnan(f.initial)) set_param(&s.first, &s.second, f.id, f.initial);
  return s;
}
QuadParams start_vehicle(const IdentificationOptions& opt) { return start_point(opt).first; }
ModelTerms start_terms(const IdentificationOptions& opt) { return start_point(opt).second; }

double scale_for(const FreeParameter& f, double x0, const QuadParams& p) {
  if (std::abs(x0) > 0.0) return std::abs(x0);
  if (f.prior_std > 0.0) return f.prior_std;
  if (std::isfinite(f.lower) && std::isfinite(f.upper)) return 0.5 * (f.upper - f.lower);
  if (f.id == IdentParam::c0) return std::max(0.01 * (std::abs(p.actuator.c1) + std::abs(p.actuator.c2)), 1e-6);
  // A torque bias of 1 % of hover thrust on the arm; a delay of 10 ms.
  if (f.id == IdentParam::tau_bx || f.id == IdentParam::tau_by || f.id == IdentParam::tau_bz)
    return std::max(0.01 * p.m * p.g * p.l, 1e-9);
  if (f.id == IdentParam::delay) return 0.01;
  return 1.0;
}

bool is_free(const IdentificationOptions& opt, IdentParam id) {
  for (const auto& f : opt.free)
    if (f.id == id) return true;
  return false;
}
const FreeParameter* find_free(const IdentificationOptions& opt, IdentParam id) {
  for (const auto& f : opt.free)
    if (f.id == id) return &f;
  return nullptr;
}

double clamp_to(const IdentificationOptions& opt, IdentParam id, double v) {
  const FreeParameter* f = find_free(opt, id);
  if (!f) return v;
  const double span = std::isfinite(f->upper - f->lower) ? 1e-9 * (f->upper - f->lower) : 0.0;
  return std::clamp(v, f->lower + span, f->upper - span);
}

}  // namespace identify_detail

}  // namespace qcd::design
