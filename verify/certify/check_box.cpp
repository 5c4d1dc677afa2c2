// The check of one box: the λ and k inequalities of SPEC §8 on it.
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


/// A box's label over the selected forms together.
Label detail::selected_label(const CertifyOptions& o, const std::array<Label, kFormCount>& form_label) {
  Label l = Label::holds;
  if (o.seed_form) combine(&l, form_label[kFormSeed]);
  if (o.energy_form) combine(&l, form_label[kFormEnergy]);
  return l;
}

CertBox check_box(const CertifyOptions& o, const ParamBox& box, const std::vector<std::array<bool, 2>>& proved,
                  DplusCache& cache, DplusMode mode) {
  cache_impl(cache).check_envelope(o);
  cache_impl(cache).ensure_relevance(o);
  CertBox out;
  out.box = box;
  const std::size_t n = o.channels.size();
  out.channels.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Channel ch = o.channels[j];
    const CertGains& g = o.gains[ch];
    ChannelCheck& c = out.channels[j];
    c.channel = ch;
    c.dplus_lower = c.dplus_upper = std::nan("");
    // SPEC §8, seed λ form: λ > 1/(β kd) on the whole box.
    const Interval rhs = Interval(1.0) / (channel_beta(ch, box) * Interval(g.kd));
    c.lambda.lhs = g.lambda;
    c.lambda.rhs = rhs.upper();
    if (proved[j][0]) {
      c.lambda.label = Label::holds;
      c.lambda.skipped = true;
    } else if (g.lambda > rhs.upper()) {
      c.lambda.label = Label::holds;
    } else {
      const ParamPoint pw = beta_minimiser(ch, box);
      const double r = 1.0 / (channel_beta(ch, pw) * g.kd);
      if (g.lambda <= r) {
        c.lambda.label = Label::violated;
        c.lambda_fails_everywhere = g.lambda <= rhs.lower();
        if (o.seed_form) out.witnesses.push_back({pw, ch, "lambda", kFormSeed, g.lambda, r, {}});
      }
    }
    // k > d⁺/β: k·min β > d⁺(B).
    c.k.lhs = (Interval(g.k) * channel_beta(ch, box)).lower();
    if (proved[j][1] && mode == DplusMode::decide) {
      c.k.label = Label::holds;
      c.k.skipped = true;
      continue;
    }
    const KDecision d = refine_k(o, ch, box, cache_impl(cache), mode, c.k.lhs);
    c.dplus_lower = d.lower;
    c.dplus_upper = d.upper;
    c.k.rhs = d.upper;
    c.has_dplus_witness = d.witness.valid;
    if (d.witness.valid) c.dplus_witness = d.witness.z;
    if (d.upper < c.k.lhs) {
      c.k.label = Label::holds;
      continue;
    }
    if (!d.witness.valid) continue;
    // The witness z attains |d_i(z)| ≥ lower; it violates at its own p when |d_i(z)| ≥ k β(p).
    const ParamPoint& pw = d.witness.p;
    const auto [lhs, lhs_upper] = k_beta(g, ch, pw);
    if (!(d.witness.d_lower >= lhs_upper && d.witness.d >= lhs)) continue;
    c.k.label = Label::violated;
    // Fails on all of B when k·max β ≤ min over p ∈ B of |d_i| at the witness's (t, x, u).
    Coordinates<Interval> zi;
    for (int v = 0; v < kVarCount; ++v) zi[v] = Interval(d.witness.z[v]);
    for (int q = 0; q < kParamCount; ++q)
      if (enters(q) && !is_range_param(q)) zi[var_of(q)] = Interval(box.lower[q], box.upper[q]);
    zi[kVarNoise] = Interval(std::min(d.witness.z[kVarNoise], box.lower[kPASn]));
    zi[kVarWind] = Interval(std::min(d.witness.z[kVarWind], box.lower[kPWind]));
    const Interval dz = lumped_disturbance<Interval>(o.envelope.model, ch, zi);
    c.k_fails_everywhere = (Interval(g.k) * channel_beta(ch, box)).upper() <= mignitude(dz);
    for (int f = 0; f < kFormCount; ++f)
      if (f == kFormSeed ? o.seed_form : o.energy_form)
        out.witnesses.push_back({pw, ch, "k", f, lhs, d.witness.d, d.witness.z});
  }
  // Energy form: any λ > 0.
  for (std::size_t j = 0; j < n; ++j) {
    const Channel ch = o.channels[j];
    const CertGains& g = o.gains[ch];
    ChannelCheck& c = out.channels[j];
    const double dp = c.dplus_upper;
    c.ultimate_bound = g.lambda > 0.0 ? (Interval(g.k) / Interval(g.lambda) +
                                         Interval(std::isnan(dp) ? 0.0 : dp) /
                                             (channel_beta(ch, box) * Interval(g.lambda)))
                                            .upper()
                                      : kInf;
    if (std::isnan(dp)) c.ultimate_bound = std::nan("");
    if (!(g.lambda > 0.0) && o.energy_form)
      out.witnesses.push_back({box.midpoint(), ch, "lambda_positive", kFormEnergy, g.lambda, 0.0, {}});
  }
  Label seed = Label::holds, energy = Label::holds;
  for (const ChannelCheck& c : out.channels) {
    combine(&seed, c.lambda.label);
    combine(&seed, c.k.label);
    combine(&energy, c.k.label);
    if (!(o.gains[c.channel].lambda > 0.0)) energy = Label::violated;
  }
  out.form_label = {seed, energy};
  for (const ChannelCheck& c : out.channels) {
    if (c.lambda_fails_everywhere || c.k_fails_everywhere) out.form_wholly_violated[kFormSeed] = true;
    if (c.k_fails_everywhere || !(o.gains[c.channel].lambda > 0.0)) out.form_wholly_violated[kFormEnergy] = true;
  }
  out.wholly_violated = (o.seed_form && out.form_wholly_violated[kFormSeed]) ||
                        (o.energy_form && out.form_wholly_violated[kFormEnergy]);
  out.label = selected_label(o, out.form_label);
  return out;
}

}  // namespace qcd::verify
