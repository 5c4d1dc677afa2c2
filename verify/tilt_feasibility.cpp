#include "verify/tilt_feasibility.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace qcd::verify {

namespace {

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// d⁺_x and d⁺_y over the envelope with s_en over [lo, hi]; false (and the
/// bound's message) when the bound could not run.
bool translational_bounds(const TiltFeasibilityOptions& o, double s_lo, double s_hi, ChannelBound* x, ChannelBound* y,
                          std::string* message) {
  BoundProblem p = o.envelope;
  p.set(kVarSEn, s_lo, s_hi);
  p.channels = {kChX, kChY};
  BoundOptions b = o.bound;
  b.progress = nullptr;
  const BoundSummary s = worst_case_bound(p, b);
  if (s.channels.size() != 2) {
    *message = s.message.empty() ? "the bound of d+_x, d+_y did not run" : s.message;
    return false;
  }
  for (const ChannelBound& c : s.channels) (c.channel == kChX ? *x : *y) = c;
  if (s.interrupted) *message = "interrupted";
  return !s.interrupted;
}

void fill_axis(TiltAxis* a, Channel ch, const ChannelBound& c, double a_max, double margin) {
  a->channel = ch;
  a->dplus_lower = c.lower;
  a->dplus_upper = c.upper;
  a->k_min = (1.0 + margin) * c.upper;
  a->necessary = c.upper < a_max;
  a->violated = c.lower >= a_max;
  a->gain_room = a->k_min <= a_max;
}

}  // namespace

bool TiltFeasibilityOptions::is_valid(std::string* error) const {
  std::ostringstream why;
  std::string e;
  if (!envelope.is_valid(&e)) why << "envelope: " << e << "; ";
  if (!(max_tilt > 0.0 && max_tilt < M_PI / 2)) why << "max_tilt must be in (0, pi/2) rad, found " << max_tilt << "; ";
  if (!(margin >= 0.0) || !std::isfinite(margin)) why << "margin must be a finite number >= 0; ";
  if (!(s_en_tolerance > 0.0)) why << "s_en_tolerance must be > 0; ";
  if (!(s_en_search_max > 0.0) || !std::isfinite(s_en_search_max)) why << "s_en_search_max must be finite and > 0; ";
  if (!bound.is_valid(&e)) why << "bound: " << e << "; ";
  const std::string s = why.str();
  if (error) *error = s.empty() ? "" : s.substr(0, s.size() - 2);
  return s.empty();
}

double smallest_thrust_acceleration(const BoundProblem& envelope) {
  const double g = envelope.model.nominal.g, m_hat = envelope.model.nominal.m;
  const auto largest = [&](int var) { return std::max(std::abs(envelope.lower[var]), std::abs(envelope.upper[var])); };
  const double phi = largest(state_var(kPhi)), theta = largest(state_var(kTheta));
  const double tilt_cos = std::max(std::cos(phi) * std::cos(theta), 0.3);
  const double uz_min = std::max(envelope.lower[input_var(kUz)], 0.0);
  return std::max(0.1 * g, uz_min * tilt_cos / m_hat);
}

TiltFeasibility tilt_feasibility(const TiltFeasibilityOptions& o) {
  TiltFeasibility r;
  std::string why;
  if (!o.is_valid(&why)) {
    r.message = "invalid options: " + why;
    return r;
  }
  r.a_g_min = smallest_thrust_acceleration(o.envelope);
  r.a_max = r.a_g_min * std::tan(o.max_tilt);
  ChannelBound bx, by;
  const double s_lo = o.envelope.lower[kVarSEn], s_hi = o.envelope.upper[kVarSEn];
  if (!translational_bounds(o, s_lo, s_hi, &bx, &by, &r.message)) return r;
  ++r.bounds_computed;
  fill_axis(&r.x, kChX, bx, r.a_max, o.margin);
  fill_axis(&r.y, kChY, by, r.a_max, o.margin);

  if (o.find_s_en_limit) {
    // The necessary condition over s_en ∈ [0, s] is monotone in s: bisect
    // between a scale where it is proved (lo) and one where it is not (hi).
    const auto proved = [&](double s, bool* ok) {
      ChannelBound cx, cy;
      *ok = translational_bounds(o, 0.0, s, &cx, &cy, &r.message);
      ++r.bounds_computed;
      return *ok && cx.upper < r.a_max && cy.upper < r.a_max;
    };
    bool ok = true;
    if (!proved(0.0, &ok)) {
      if (!ok) return r;
      r.s_en_limit = 0.0;
    } else {
      double lo = 0.0, hi = std::max(s_hi, o.s_en_tolerance);
      bool bracketed = false;
      for (;;) {
        if (!proved(hi, &ok)) {
          if (!ok) return r;
          bracketed = true;
          break;
        }
        lo = hi;
        if (hi >= o.s_en_search_max) break;
        hi = std::min(2.0 * hi, o.s_en_search_max);
      }
      while (bracketed && hi - lo > o.s_en_tolerance) {
        const double mid = 0.5 * (lo + hi);
        const bool holds = proved(mid, &ok);
        if (!ok) return r;
        (holds ? lo : hi) = mid;
      }
      r.s_en_limit = lo;
    }
  }

  const auto s_text = [&] {
    return s_lo == s_hi ? "s_en = " + number_text(s_hi) : "s_en up to " + number_text(s_hi);
  };
  for (const TiltAxis* a : {&r.x, &r.y}) {
    const std::string n = a->channel == kChX ? "x" : "y";
    if (!a->necessary) {
      r.binding = "d⁺_" + n + " = " + number_text(a->dplus_upper) + (a->violated ? " > " : " (upper bound) ≥ ") +
                  "a_max = " + number_text(r.a_max) + ": no gains can hold at " + s_text();
      break;
    }
    if (!a->gain_room) {
      r.binding = "k_" + n + " ≥ (1 + margin)·d⁺_" + n + " = " + number_text(a->k_min) + " > a_max = " +
                  number_text(r.a_max) + ": the switching gain does not fit under the tilt limit at " + s_text();
      break;
    }
  }
  if (!r.binding.empty() && std::isfinite(r.s_en_limit))
    r.binding += r.s_en_limit > 0.0 ? " (the condition holds up to s_en = " + number_text(r.s_en_limit) + ")"
                                    : " (it fails even at s_en = 0)";
  if (!r.binding.empty() && r.a_g_min <= 0.1 * o.envelope.model.nominal.g)
    r.binding += "; a_g,min is the 0.1 g thrust floor because the input box lets u_z fall to " +
                 number_text(o.envelope.lower[input_var(kUz)]) + " N";
  return r;
}

}  // namespace qcd::verify
