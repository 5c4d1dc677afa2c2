#include "loop/requirement_penalties.hpp"

#include <cmath>
#include <variant>

#include "core/run_signals.hpp"
#include "core/state.hpp"

namespace qcd::loop {

namespace {

using Op = Requirement::Op;

/// The channel whose state column `signal` of run_signal_names() is, or −1.
int channel_of_signal(int signal) {
  const std::vector<std::string> names = run_signal_names(true);
  if (signal < 0 || std::size_t(signal) >= names.size()) return -1;
  for (int c = 0; c < kChannelCount; ++c)
    if (names[std::size_t(signal)] == kChannelNames[std::size_t(c)]) return c;
  return -1;
}

}  // namespace

std::optional<SettleRequirement> settle_requirement(const Requirement& r) {
  const auto& n = r.nodes();
  const auto at = [&](int i) -> const Requirement::Node* {
    return i >= 0 && std::size_t(i) < n.size() ? &n[std::size_t(i)] : nullptr;
  };
  // eventually[0, by] always[0, inf) (tol·|final(ref) − initial(sig)| >= |sig − final(ref)|)
  const auto* outer = at(r.root());
  if (!outer || outer->op != Op::eventually || outer->lo != 0.0) return std::nullopt;
  const auto* inner = at(outer->a);
  if (!inner || inner->op != Op::always || inner->lo != 0.0 || std::isfinite(inner->hi)) return std::nullopt;
  const auto* pred = at(inner->a);
  if (!pred || pred->op != Op::predicate || !pred->ge) return std::nullopt;
  const auto* band = at(pred->a);
  const auto* err = at(pred->b);
  if (!band || band->op != Op::mul || !err || err->op != Op::abs) return std::nullopt;
  const auto* tol = at(band->a);
  const auto* abs_step = at(band->b);
  if (!tol || tol->op != Op::constant || !abs_step || abs_step->op != Op::abs) return std::nullopt;
  const auto* step = at(abs_step->a);
  const auto* diff = at(err->a);
  if (!step || step->op != Op::sub || !diff || diff->op != Op::sub) return std::nullopt;
  const auto* fin = at(step->a);
  const auto* ini = at(step->b);
  const auto* sig = at(diff->a);
  const auto* fin2 = at(diff->b);
  if (!fin || fin->op != Op::final || !ini || ini->op != Op::initial || !sig || sig->op != Op::signal || !fin2 ||
      fin2->op != Op::final)
    return std::nullopt;
  if (ini->signal != sig->signal || fin->signal != fin2->signal) return std::nullopt;
  const int channel = channel_of_signal(sig->signal);
  if (channel < 0) return std::nullopt;
  return SettleRequirement{channel, tol->value, outer->hi};
}

std::vector<design::SettlePenalty> settle_penalties(const std::vector<verify::NamedRequirement>& requirements,
                                                    const design::DesignScenario& scenario, double target_fraction) {
  std::vector<design::SettlePenalty> out;
  const auto* step = std::get_if<StepTrajectory>(&scenario.trajectory);
  if (!step) return out;
  for (const verify::NamedRequirement& q : requirements) {
    const std::optional<SettleRequirement> s = settle_requirement(q.formula);
    if (!s || !(s->channel == kChZ || s->channel == kChX || s->channel == kChY)) continue;
    const int axis = s->channel == kChX ? 0 : s->channel == kChY ? 1 : 2;
    const double start = scenario.x0(kChannelState[std::size_t(s->channel)]);
    const double band = s->tol * std::abs(step->to()(axis) - start);
    if (!(band > 0.0) || !std::isfinite(s->by)) continue;
    design::SettlePenalty p;
    p.channel = s->channel;
    p.band = band;
    p.target = target_fraction * band;
    p.after = s->by;
    out.push_back(p);
  }
  return out;
}

}  // namespace qcd::loop
