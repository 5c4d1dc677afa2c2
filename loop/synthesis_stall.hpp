#pragma once
/// A synthesis that could not move, said as such (issue 17) — Ceres calls
/// it CONVERGENCE (parameter tolerance after a zero step). When a design
/// scenario's run chatters into a limit cycle or is chaotic at the starting
/// gains (the seed's switching gains with a thin boundary layer under a
/// motor lag), its sensitivities grow without bound — gradient max-norms of
/// 1e24–1e33 for costs of order 1 — and Ceres' every step is rejected: the
/// synthesis "ends" where it started. Read from the iteration history alone.
#include <cstdio>
#include <string>
#include <vector>

#include "design/synthesize.hpp"

namespace qcd::loop {

/// The largest gradient max-norm over cost ratio below which a stalled
/// synthesis is only slow, not stuck on a non-differentiable cost.
inline constexpr double kStallGradientRatio = 1e8;

/// Empty, or one sentence: no step after the start was accepted. When the
/// gradient there is kStallGradientRatio times the cost or more, says why.
inline std::string synthesis_stall(const std::vector<design::IterationRecord>& history, const std::string& termination) {
  if (history.empty()) return {};
  for (std::size_t i = 1; i < history.size(); ++i)
    if (history[i].successful && history[i].step_norm > 0.0) return {};
  const design::IterationRecord& start = history.front();
  char buf[480];
  if (start.gradient_norm >= kStallGradientRatio * (1.0 + start.cost))
    std::snprintf(buf, sizeof buf,
                  "the synthesis made no step: at the start the cost's gradient has max-norm %.3g for a cost of %.4g — a "
                  "design run that chatters into a limit cycle or is chaotic at these gains (its sensitivities grow "
                  "without bound), so the gains are unchanged; widen the boundary layer or shorten that scenario",
                  start.gradient_norm, start.cost);
  else
    std::snprintf(buf, sizeof buf, "the synthesis made no step from the start (Ceres: %s); the gains are unchanged",
                  termination.substr(0, 200).c_str());
  return buf;
}

}  // namespace qcd::loop
