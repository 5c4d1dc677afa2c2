#pragma once
/// SPEC §7 metrics of every channel of a recorded closed-loop run, measured
/// as `qcd simulate` measures them: on a step trajectory φ and θ are held
/// level (regulated against 0), every other channel against its reference.
/// One place for the synthesis's before/after evaluation, Monte Carlo runs
/// and run_closed_loop_case().
#include <array>

#include "core/closed_loop.hpp"
#include "core/metrics.hpp"

namespace qcd {

/// Empty metrics when the record has fewer than two samples.
std::array<ChannelMetrics, kChannelCount> record_metrics(const ClosedLoopRecord& record, bool step_trajectory,
                                                         const MetricOptions& options = {});

}  // namespace qcd
