#pragma once
/// Internal to qcd::design: a plain parallel loop for independent work items.
#include <functional>

namespace qcd::design::detail {

/// Runs f(i) for i in [0, n) on up to `threads` threads (items taken in
/// order by whichever thread is free; f must not depend on which).
void parallel_for(int n, int threads, const std::function<void(int)>& f);

}  // namespace qcd::design::detail
