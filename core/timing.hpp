#pragma once
/// Wall-clock timing of long operations: the `seconds` of their Summaries and
/// the pacing of progress lines. One clock and one helper for every library.
#include <chrono>

namespace qcd {

using SteadyClock = std::chrono::steady_clock;

/// Seconds elapsed since t0 on the steady clock.
inline double seconds_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace qcd
