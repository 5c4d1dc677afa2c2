// Boxes of parameters: names, feasibility, β, the nominal point, option checks.
#include "verify/certify/internal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace qcd::verify {


int param_index(std::string_view name) {
  const std::optional<Param> p = find_param(name);
  return p ? box_index(*p) : -1;
}

std::string_view label_name(Label l) {
  switch (l) {
    case Label::holds: return "holds";
    case Label::violated: return "violated";
    case Label::infeasible: return "infeasible";
    default: return "undecided";
  }
}

Feasibility inertia_feasibility(const ParamBox& box) {
  return inertia_box_feasibility({box.lower[kPJxx], box.lower[kPJyy], box.lower[kPJzz]},
                                 {box.upper[kPJxx], box.upper[kPJyy], box.upper[kPJzz]});
}

bool inertia_feasible(const ParamPoint& p) { return physical_inertias(p[kPJxx], p[kPJyy], p[kPJzz]); }

double ParamBox::volume_fraction(const ParamBox& root) const {
  double v = 1.0;
  for (int j = 0; j < kParamCount; ++j)
    if (root.upper[j] > root.lower[j]) v *= (upper[j] - lower[j]) / (root.upper[j] - root.lower[j]);
  return v;
}

bool ParamBox::contains(const ParamPoint& p) const {
  for (int j = 0; j < kParamCount; ++j)
    if (!(p[j] >= lower[j] && p[j] <= upper[j])) return false;
  return true;
}

ParamPoint ParamBox::midpoint() const {
  ParamPoint p;
  for (int j = 0; j < kParamCount; ++j) p[j] = lower[j] == upper[j] ? lower[j] : 0.5 * (lower[j] + upper[j]);
  return p;
}

double channel_beta(Channel ch, const ParamPoint& p) {
  switch (ch) {
    case kChPhi: return p[kPL] / p[kPJxx];
    case kChTheta: return p[kPL] / p[kPJyy];
    case kChPsi: return 1.0 / p[kPJzz];
    default: return 1.0;
  }
}

Interval channel_beta(Channel ch, const ParamBox& b) {
  auto iv = [&](int j) { return Interval(b.lower[j], b.upper[j]); };
  switch (ch) {
    case kChPhi: return iv(kPL) / iv(kPJxx);
    case kChTheta: return iv(kPL) / iv(kPJyy);
    case kChPsi: return Interval(1.0) / iv(kPJzz);
    default: return Interval(1.0);
  }
}

ParamPoint beta_minimiser(Channel ch, const ParamBox& b) {
  ParamPoint p = b.midpoint();
  p[kPL] = b.lower[kPL];
  if (ch == kChPhi) p[kPJxx] = b.upper[kPJxx];
  if (ch == kChTheta) p[kPJyy] = b.upper[kPJyy];
  if (ch == kChPsi) p[kPJzz] = b.upper[kPJzz];
  return p;
}

BoundProblem CertifyOptions::problem_over(const ParamBox& b) const {
  BoundProblem p = envelope;
  for (int j = 0; j < kParamCount; ++j) {
    if (!enters(j)) continue;
    if (is_range_param(j))
      p.set(BoundVar(var_of(j)), 0.0, b.upper[j]);
    else
      p.set(BoundVar(var_of(j)), b.lower[j], b.upper[j]);
  }
  return p;
}

ParamPoint CertifyOptions::nominal() const {
  const QuadParams& n = envelope.model.nominal;
  // Vehicle parameters from the controller's vehicle, disturbance scales
  // (and the ranges' upper ends) from the envelope.
  ParamPoint p;
  for (int j = 0; j < kParamCount; ++j) {
    const Param q = kBoxParams[static_cast<std::size_t>(j)];
    p[j] = param_info(q).home == ParamHome::vehicle ? vehicle_value(n, q) : envelope.upper[var_of(j)];
  }
  return p;
}

bool CertifyOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  if (inertia_feasibility(box) == Feasibility::none)
    why << "box: holds no physical vehicle (an inertia triangle inequality Jxx + Jyy >= Jzz, Jyy + Jzz >= Jxx or "
           "Jzz + Jxx >= Jyy fails on all of it); ";
  for (int j = 0; j < kParamCount; ++j) {
    const std::string name(kParamNames[j]);
    if (!std::isfinite(box.lower[j]) || !std::isfinite(box.upper[j]))
      why << name << ": bounds must be finite; ";
    else if (box.lower[j] > box.upper[j])
      why << name << ": empty range, lower " << box.lower[j] << " > upper " << box.upper[j] << "; ";
  }
  auto sign = [](int j) { return param_info(kBoxParams[static_cast<std::size_t>(j)]).sign; };
  for (int j = 0; j < kParamCount; ++j)
    if (sign(j) == ParamSign::positive && !(box.lower[j] > 0.0))
      why << kParamNames[j] << ": must be > 0 on the whole box, found lower " << box.lower[j] << "; ";
  for (int j = 0; j < kParamCount; ++j)
    if (sign(j) == ParamSign::nonnegative && box.lower[j] < 0.0)
      why << kParamNames[j] << ": must be >= 0, found lower " << box.lower[j] << "; ";
  if (channels.empty()) why << "channels: none selected; ";
  for (Channel ch : channels) {
    const CertGains& g = gains[ch];
    if (!std::isfinite(g.lambda) || !std::isfinite(g.k) || !(g.kd > 0.0))
      why << "gains of " << kChannelNames[ch] << ": need finite lambda, k and kd > 0; ";
  }
  if (!seed_form && !energy_form) why << "inequalities: none selected; ";
  if (!(width_limit > 0.0) || !(width_limit <= 1.0)) why << "width_limit must be in (0, 1]; ";
  if (max_boxes < 1) why << "max_boxes must be >= 1; ";
  if (!(time_limit > 0.0)) why << "time_limit must be > 0; ";
  if (threads < 1) why << "threads must be >= 1; ";
  std::string e;
  BoundProblem p = envelope;
  if (!p.is_valid(&e)) why << "envelope: " << e << "; ";
  if (!bound.is_valid(&e)) why << "bound options: " << e << "; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

}  // namespace qcd::verify
