// Open-loop prediction on held-out data (issue 18): how well a parameter set
// predicts body rates and specific force over short horizons it was not
// fitted on, beside the "hold" baseline.
#include <cmath>
#include <sstream>

#include "design/identify/internal.hpp"

namespace qcd::design {

using namespace identify_detail;

std::string ValidationResult::brief() const {
  std::ostringstream s;
  s << name << ": " << horizons << " horizons of " << horizon * 1e3 << " ms (starting " << warmup * 1e3
    << " ms or more after a lag restart), " << samples << " samples; RMS gyro x, y, z (rad/s), specific force z (m/s^2):";
  for (const auto& e : errors)
    s << "\n  " << e.name << ": " << e.rms(0) << ", " << e.rms(1) << ", " << e.rms(2) << ", " << e.rms(3);
  return s.str();
}

ValidationResult validate_prediction(const FlightLog& log, const std::vector<std::pair<double, double>>& windows,
                                     double horizon, const std::vector<PredictionSet>& sets, double gap_factor) {
  ValidationResult out;
  out.horizon = horizon;
  IdentificationOptions cut;
  cut.windows = windows;
  cut.segment_length = horizon;
  cut.gap_factor = gap_factor;
  cut.min_segment_samples = 3;
  const double gap = gap_factor * median_step(log);
  // The lagged commands restart (at the command) at the log's start, after
  // a gap and after all motors were off: the actuator state is not known
  // there. Horizons start only 5 motor lags (of the slowest set, ≥ 0.1 s) after a restart.
  double slowest = 0.0;
  for (const auto& s : sets) slowest = std::max(slowest, s.vehicle.actuator.motor_lag);
  out.warmup = std::max(0.1, 5.0 * slowest);
  std::vector<double> since(log.size(), 0.0);
  double restart = log.t.front();
  for (std::size_t k = 0; k < log.size(); ++k) {
    if (k > 0 && lag_restarts_at(log, k, gap)) restart = log.t[k];
    since[k] = log.t[k] - restart;
  }
  std::vector<Segment> horizons;
  for (const Segment& h : cut_segments(log, cut))
    if (since[h.begin] >= out.warmup) horizons.push_back(h);
  out.horizons = long(horizons.size());
  // hold, then each set.
  std::vector<Vec4<double>> sum2(sets.size() + 1, Vec4<double>::Zero());
  out.predicted.assign(sets.size() + 1, {});
  std::vector<ModelContext> contexts(sets.size());
  std::vector<std::vector<Vec4<double>>> lagged(sets.size());
  for (std::size_t i = 0; i < sets.size(); ++i) {
    ModelContext& c = contexts[i];
    c.log = &log;
    c.base = sets[i].vehicle;
    c.base_terms = sets[i].terms;
    c.delayed = sets[i].terms.delay > 0.0;
    lagged[i] = lagged_commands(log, sets[i].vehicle.actuator.motor_lag, gap, sets[i].terms.delay);
  }
  for (const Segment& h : horizons) {
    const std::size_t k0 = h.begin;
    const Vec4<double> first(log.gyro[k0](0), log.gyro[k0](1), log.gyro[k0](2), log.specific_force_z[k0]);
    for (std::size_t k = k0 + 1; k < h.end; ++k) {
      const Vec4<double> y(log.gyro[k](0), log.gyro[k](1), log.gyro[k](2), log.specific_force_z[k]);
      out.t.push_back(log.t[k]);
      out.measured.push_back(y);
      out.predicted[0].push_back(first);
      sum2[0] += (first - y).cwiseAbs2();
    }
    for (std::size_t i = 0; i < sets.size(); ++i) {
      double state[7];
      for (int a = 0; a < 3; ++a) state[a] = log.gyro[k0](a);
      for (int a = 0; a < 4; ++a) state[3 + a] = std::clamp(lagged[i][k0](a), 0.0, 1.0);
      std::vector<Vec4<double>> pred;
      SegmentCost(&contexts[i], h).predict(state, {}, &pred);
      for (std::size_t k = k0 + 1; k < h.end; ++k) {
        const Vec4<double>& p = pred[k - k0];
        out.predicted[i + 1].push_back(p);
        sum2[i + 1] += (p - out.measured[out.measured.size() - (h.end - k)]).cwiseAbs2();
      }
    }
    out.samples += long(h.end - k0 - 1);
  }
  for (std::size_t i = 0; i <= sets.size(); ++i) {
    PredictionError e;
    e.name = i == 0 ? "hold" : sets[i - 1].name;
    if (out.samples > 0) e.rms = (sum2[i] / double(out.samples)).cwiseSqrt();
    else e.rms.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.errors.push_back(e);
  }
  return out;
}

}  // namespace qcd::design
