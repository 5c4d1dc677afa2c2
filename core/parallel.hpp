#pragma once
/// The one parallel loop every module uses for independent work items
/// (closed-loop runs of a batch, per-segment and per-scenario evaluations):
/// each item writes its result at its own index, so results have the same
/// bits for any thread count.
#include <functional>

namespace qcd {

/// Runs f(i) for i in [0, n) on up to `threads` threads (items taken in
/// order by whichever thread is free; f must not depend on which).
void parallel_for(int n, int threads, const std::function<void(int)>& f);

}  // namespace qcd
