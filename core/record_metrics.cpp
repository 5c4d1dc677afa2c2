#include "core/record_metrics.hpp"

#include <vector>

namespace qcd {

std::array<ChannelMetrics, kChannelCount> record_metrics(const ClosedLoopRecord& rec, bool step_trajectory,
                                                         const MetricOptions& options) {
  std::array<ChannelMetrics, kChannelCount> m;
  if (rec.size() < 2) return m;
  const std::vector<double> zero(rec.size(), 0.0);
  for (int c = 0; c < kChannelCount; ++c) {
    std::vector<double> y(rec.size());
    for (std::size_t k = 0; k < y.size(); ++k) y[k] = rec.state[k](kChannelState[std::size_t(c)]);
    MetricOptions mo = options;
    const bool level = step_trajectory && (c == kChPhi || c == kChTheta);
    if (level) mo.kind = ReferenceKind::regulation;
    m[std::size_t(c)] = channel_metrics(rec.t, level ? zero : rec.ref[std::size_t(c)], y, rec.u[std::size_t(c)], mo);
  }
  return m;
}

}  // namespace qcd
