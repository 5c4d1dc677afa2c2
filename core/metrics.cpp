#include "core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace qcd {
namespace {

void check_signal(const std::vector<double>& v, std::size_t n, const char* name) {
  if (v.size() != n)
    throw std::invalid_argument(std::string("channel_metrics: ") + name + " has " + std::to_string(v.size()) +
                                " samples, expected " + std::to_string(n) + " (one per time)");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(std::string("channel_metrics: ") + name + " sample " + std::to_string(i) +
                                  " is not finite");
}

void check_inputs(const std::vector<double>& t, const std::vector<double>& reference,
                  const std::vector<double>& output, const std::vector<double>* input) {
  const std::size_t n = t.size();
  if (n < 2) throw std::invalid_argument("channel_metrics: need at least 2 samples, got " + std::to_string(n));
  check_signal(t, n, "t");
  for (std::size_t i = 1; i < n; ++i)
    if (!(t[i] > t[i - 1]))
      throw std::invalid_argument("channel_metrics: times must increase strictly; sample " + std::to_string(i) +
                                  " has t = " + std::to_string(t[i]) + " after " + std::to_string(t[i - 1]));
  check_signal(reference, n, "reference");
  check_signal(output, n, "output");
  if (input != nullptr && !input->empty()) check_signal(*input, n, "input");
}

// The signals below are functions of the sample index (lambdas), so that no
// per-call vectors are allocated: a 50-s run at 1 ms has 50 001 samples.

/// ∫ f dt from t_start to the end, trapezoid rule on the samples, with f
/// interpolated linearly at t_start.
template <class F>
double integral_from(const std::vector<double>& t, const F& f, double t_start) {
  const std::size_t n = t.size();
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double a = t[i], b = t[i + 1];
    if (b <= t_start) continue;
    if (a >= t_start) {
      sum += 0.5 * (f(i) + f(i + 1)) * (b - a);
    } else {
      const double fs = f(i) + (f(i + 1) - f(i)) * (t_start - a) / (b - a);
      sum += 0.5 * (fs + f(i + 1)) * (b - t_start);
    }
  }
  return sum;
}

/// First time the normalised progress p reaches `level` (linear interpolation).
template <class F>
std::optional<double> first_crossing(const std::vector<double>& t, const F& p, double level) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (p(i) >= level) {
      if (i == 0) return t[0];
      return t[i - 1] + (level - p(i - 1)) / (p(i) - p(i - 1)) * (t[i] - t[i - 1]);
    }
  }
  return std::nullopt;
}

/// SPEC §7 settling: the last time |dev| leaves [0, band], counted from t = 0;
/// 0 if it never leaves the band, null if it is outside at the end.
template <class F>
std::optional<double> settling(const std::vector<double>& t, const F& dev, double band) {
  const std::size_t n = t.size();
  std::size_t last_out = n;
  for (std::size_t i = n; i-- > 0;) {
    if (std::abs(dev(i)) > band) {
      last_out = i;
      break;
    }
  }
  if (last_out == n) return 0.0;
  if (last_out == n - 1) return std::nullopt;
  const double a = std::abs(dev(last_out)), b = std::abs(dev(last_out + 1));
  const double frac = (a - band) / (a - b);
  return t[last_out] + frac * (t[last_out + 1] - t[last_out]);
}

double reference_tolerance(const std::vector<double>& reference) {
  double scale = 1.0;
  for (double r : reference) scale = std::max(scale, std::abs(r));
  return 1e-12 * scale;
}

}  // namespace

ReferenceKind classify_reference(const std::vector<double>& t, const std::vector<double>& reference,
                                 const std::vector<double>& output, const MetricOptions& options) {
  check_inputs(t, reference, output, nullptr);
  if (options.kind != ReferenceKind::automatic) return options.kind;
  const std::size_t n = t.size();
  const double tol = reference_tolerance(reference);
  const double r_f = reference.back();
  bool rising = true, falling = true;
  for (std::size_t i = 1; i < n; ++i) {
    const double d = reference[i] - reference[i - 1];
    rising = rising && d >= -tol;
    falling = falling && d <= tol;
  }
  bool settled_reference = true;
  const double window_start = t.back() - options.steady_window;
  for (std::size_t i = 0; i < n; ++i)
    if (t[i] >= window_start && std::abs(reference[i] - r_f) > tol) settled_reference = false;
  if ((rising || falling) && settled_reference && std::abs(r_f - output.front()) > options.min_step)
    return ReferenceKind::step;
  bool zero = true;
  for (double r : reference) zero = zero && std::abs(r) <= 1e-12;
  return zero ? ReferenceKind::regulation : ReferenceKind::tracking;
}

ChannelMetrics channel_metrics(const std::vector<double>& t, const std::vector<double>& reference,
                               const std::vector<double>& output, const std::vector<double>& input,
                               const MetricOptions& options) {
  check_inputs(t, reference, output, &input);
  const std::size_t n = t.size();
  const double duration = t.back() - t.front();
  ChannelMetrics m;
  m.kind = classify_reference(t, reference, output, options);

  const auto e = [&](std::size_t i) { return reference[i] - output[i]; };
  const auto e2 = [&](std::size_t i) { return e(i) * e(i); };
  // SPEC §7: RMSE over the run, mean signed e over the last steady_window.
  m.rmse = std::sqrt(integral_from(t, e2, t.front()) / duration);
  const double window_start = std::max(t.front(), t.back() - options.steady_window);
  m.steady_state_error = integral_from(t, e, window_start) / (t.back() - window_start);
  // Residual oscillation: peak-to-peak of e over the last residual_window
  // (a limit cycle shows as a large value where the mean error is small).
  {
    const double from = std::max(t.front(), t.back() - options.residual_window);
    double lo = e(n - 1), hi = e(n - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (t[i] >= from) {
        lo = std::min(lo, e(i));
        hi = std::max(hi, e(i));
      }
    m.residual_oscillation = hi - lo;
  }

  if (!input.empty()) {
    double effort = 0.0, variation = 0.0;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      effort += input[i] * input[i] * (t[i + 1] - t[i]);  // zero-order hold over [t_i, t_{i+1})
      variation += std::abs(input[i + 1] - input[i]);
    }
    m.control_effort = effort;
    m.chattering = variation / duration;
  }

  if (m.kind == ReferenceKind::step) {
    const double r_f = reference.back();
    const double y0 = output.front();
    const double delta = r_f - y0;
    if (std::abs(delta) > 0.0) {
      const auto progress = [&](std::size_t i) { return (output[i] - y0) / delta; };
      const auto dev = [&](std::size_t i) { return output[i] - r_f; };
      const std::optional<double> t10 = first_crossing(t, progress, 0.1);
      const std::optional<double> t90 = first_crossing(t, progress, 0.9);
      if (t10 && t90) m.rise_time = *t90 - *t10;
      std::size_t peak = 0;
      for (std::size_t i = 1; i < n; ++i)
        if (progress(i) > progress(peak)) peak = i;
      const double over = progress(peak) - 1.0;
      m.overshoot = 100.0 * std::max(0.0, over);
      if (over > 0.0) m.peak_time = t[peak];
      m.settling_time = settling(t, dev, options.settle_band * std::abs(delta));
    }
  } else if (m.kind == ReferenceKind::regulation) {
    std::size_t k = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (std::abs(e(i)) > std::abs(e(k))) k = i;
    const double peak = std::abs(e(k));
    m.overshoot = peak;
    m.signed_peak_deviation = -e(k);
    m.peak_time = t[k];
    const double scale = options.regulation_scale > 0.0 ? options.regulation_scale : peak;
    m.settling_time = settling(t, e, options.settle_band * scale);
  }
  return m;
}

}  // namespace qcd
