#pragma once
/// The design loop's translation of SPEC §11 requirements into synthesis
/// penalties (design::SettlePenalty): the certificate and the falsification
/// judge a design, but the least-squares cost only sees what it is given —
/// RMSE over a run is dominated by the transient and does not notice a 5 cm
/// tail after the settling deadline that fails settle(z, 2 %, 8 s).
#include <optional>
#include <string>
#include <vector>

#include "core/requirements.hpp"
#include "design/synthesize.hpp"
#include "verify/falsify.hpp"

namespace qcd::loop {

/// settle(signal, tol, by) on a channel's own state, recognised in a parsed formula.
struct SettleRequirement {
  int channel = 0;   ///< kChPhi … kChY
  double tol = 0.0;  ///< fraction of the step
  double by = 0.0;   ///< deadline (s)
};

/// The settle form of `r` (the tree Requirement::parse builds for
/// settle(…) over run_signal_names()), or none: a formula that is not a
/// settle, or settles a signal that is not one of the six channels' states.
std::optional<SettleRequirement> settle_requirement(const Requirement& r);

/// For a scenario flying a step (from its x0 to the trajectory's end), one
/// penalty per settle requirement on z, x or y whose step is not zero:
/// band = tol·|step|, target = target_fraction·band, after = by. None for
/// other trajectories (a settle requirement is about the case's step).
std::vector<design::SettlePenalty> settle_penalties(const std::vector<verify::NamedRequirement>& requirements,
                                                    const design::DesignScenario& scenario, double target_fraction);

}  // namespace qcd::loop
