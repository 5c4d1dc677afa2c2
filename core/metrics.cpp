#include "core/metrics.hpp"

#include <limits>

#include "core/metrics_stream.hpp"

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

}  // namespace

namespace {
std::string sample_error(const char* name, std::size_t i) {
  return std::string("channel_metrics: ") + name + " sample " + std::to_string(i) + " is not finite";
}
}  // namespace

ChannelMetricsStream::ChannelMetricsStream(const MetricOptions& options, bool with_input)
    : options_(options), with_input_(with_input) {}

void ChannelMetricsStream::first(double t, double reference, double output) {
  const std::size_t i = n_;
  if (!std::isfinite(t)) throw std::invalid_argument(sample_error("t", i));
  if (i > 0 && !(t > t_last_))
    throw std::invalid_argument("channel_metrics: times must increase strictly; sample " + std::to_string(i) +
                                " has t = " + std::to_string(t) + " after " + std::to_string(t_last_));
  if (!std::isfinite(reference)) throw std::invalid_argument(sample_error("reference", i));
  if (!std::isfinite(output)) throw std::invalid_argument(sample_error("output", i));
  const double e = reference - output;
  if (i == 0) {
    t0_ = t;
    y0_ = output;
    min_d_ = std::numeric_limits<double>::infinity();
    max_d_ = -std::numeric_limits<double>::infinity();
    peak_abs_e_ = std::abs(e);
    peak_signed_ = -e;
    peak_t_ = t;
  } else {
    const double d = reference - r_last_;
    min_d_ = std::min(min_d_, d);
    max_d_ = std::max(max_d_, d);
    if (std::abs(e) > peak_abs_e_) {
      peak_abs_e_ = std::abs(e);
      peak_signed_ = -e;
      peak_t_ = t;
    }
  }
  max_abs_r_ = std::max(max_abs_r_, std::abs(reference));
  t_last_ = t;
  r_last_ = reference;
  e_last_ = e;
  ++n_;
}

void ChannelMetricsStream::start_second_pass() {
  second_started_ = true;
  tol_ = 1e-12 * std::max(1.0, max_abs_r_);
  delta_ = r_last_ - y0_;
  steady_from_ = std::max(t0_, t_last_ - options_.steady_window);
  residual_from_ = std::max(t0_, t_last_ - options_.residual_window);
  lo_ = hi_ = e_last_;
  step_settle_.band = options_.settle_band * std::abs(delta_);
  const double scale = options_.regulation_scale > 0.0 ? options_.regulation_scale : peak_abs_e_;
  regulation_settle_.band = options_.settle_band * scale;
}

void ChannelMetricsStream::Settling::add(std::size_t i, double t, double dev) {
  const double d = std::abs(dev);
  if (d > band) {
    out = pending = true;
    last_out = i;
    t_out = t;
    a = d;
  } else if (pending) {
    pending = false;
    t_next = t;
    b = d;
  }
}

std::optional<double> ChannelMetricsStream::Settling::value(std::size_t n) const {
  if (!out) return 0.0;
  if (last_out == n - 1) return std::nullopt;
  const double frac = (a - band) / (a - b);
  return t_out + frac * (t_next - t_out);
}

void ChannelMetricsStream::second(double t, double reference, double output, double input) {
  if (!second_started_) start_second_pass();
  const std::size_t i = m_;
  if (i >= n_) throw std::logic_error("ChannelMetricsStream: the second pass has more samples than the first");
  if (i + 1 == n_ && t != t_last_)
    throw std::logic_error("ChannelMetricsStream: the second pass ends at another time than the first");
  if (with_input_ && !std::isfinite(input)) throw std::invalid_argument(sample_error("input", i));
  const double e = reference - output;
  // The classification's window: the reference constant at r_f over the last steady_window.
  if (t >= t_last_ - options_.steady_window && std::abs(reference - r_last_) > tol_) settled_reference_ = false;
  if (i > 0) {
    // Trapezoids over [t_{i-1}, t_i]: e² over the run, e from steady_from_ (interpolated there).
    e2_sum_ += 0.5 * (ep_ * ep_ + e * e) * (t - tp_);
    if (!(t <= steady_from_)) {
      if (tp_ >= steady_from_) {
        e_sum_ += 0.5 * (ep_ + e) * (t - tp_);
      } else {
        const double fs = ep_ + (e - ep_) * (steady_from_ - tp_) / (t - tp_);
        e_sum_ += 0.5 * (fs + e) * (t - steady_from_);
      }
    }
    if (with_input_) {
      effort_ += up_ * up_ * (t - tp_);  // zero-order hold over [t_{i-1}, t_i)
      variation_ += std::abs(input - up_);
    }
  }
  if (t >= residual_from_) {
    lo_ = std::min(lo_, e);
    hi_ = std::max(hi_, e);
  }
  if (std::abs(delta_) > 0.0) {
    const double p = (output - y0_) / delta_;
    const auto crossing = [&](std::optional<double>& at, double level) {
      if (at || !(p >= level)) return;
      at = i == 0 ? t : tp_ + (level - pp_) / (p - pp_) * (t - tp_);
    };
    crossing(t10_, 0.1);
    crossing(t90_, 0.9);
    if (i == 0 || p > peak_progress_) {
      peak_progress_ = p;
      peak_progress_t_ = t;
    }
    step_settle_.add(i, t, output - r_last_);
    pp_ = p;
  }
  regulation_settle_.add(i, t, e);
  tp_ = t;
  ep_ = e;
  up_ = input;
  ++m_;
}

ReferenceKind ChannelMetricsStream::kind() const {
  if (options_.kind != ReferenceKind::automatic) return options_.kind;
  const bool rising = min_d_ >= -tol_, falling = max_d_ <= tol_;
  if ((rising || falling) && settled_reference_ && std::abs(r_last_ - y0_) > options_.min_step)
    return ReferenceKind::step;
  return max_abs_r_ <= 1e-12 ? ReferenceKind::regulation : ReferenceKind::tracking;
}

ChannelMetrics ChannelMetricsStream::result() const {
  if (n_ < 2) throw std::invalid_argument("channel_metrics: need at least 2 samples, got " + std::to_string(n_));
  if (m_ != n_)
    throw std::logic_error("ChannelMetricsStream: the second pass saw " + std::to_string(m_) + " of " +
                           std::to_string(n_) + " samples");
  ChannelMetrics m;
  m.kind = kind();
  const double duration = t_last_ - t0_;
  // SPEC §7: RMSE over the run, mean signed e over the last steady_window,
  // peak-to-peak of e over the last residual_window (a limit cycle shows as a
  // large value where the mean error is small).
  m.rmse = std::sqrt(e2_sum_ / duration);
  m.steady_state_error = e_sum_ / (t_last_ - steady_from_);
  m.residual_oscillation = hi_ - lo_;
  if (with_input_) {
    m.control_effort = effort_;
    m.chattering = variation_ / duration;
  }
  if (m.kind == ReferenceKind::step) {
    if (std::abs(delta_) > 0.0) {
      if (t10_ && t90_) m.rise_time = *t90_ - *t10_;
      const double over = peak_progress_ - 1.0;
      m.overshoot = 100.0 * std::max(0.0, over);
      if (over > 0.0) m.peak_time = peak_progress_t_;
      m.settling_time = step_settle_.value(n_);
    }
  } else if (m.kind == ReferenceKind::regulation) {
    m.overshoot = peak_abs_e_;
    m.signed_peak_deviation = peak_signed_;
    m.peak_time = peak_t_;
    m.settling_time = regulation_settle_.value(n_);
  }
  return m;
}

ReferenceKind classify_reference(const std::vector<double>& t, const std::vector<double>& reference,
                                 const std::vector<double>& output, const MetricOptions& options) {
  check_inputs(t, reference, output, nullptr);
  ChannelMetricsStream s(options, false);
  for (std::size_t i = 0; i < t.size(); ++i) s.first(t[i], reference[i], output[i]);
  for (std::size_t i = 0; i < t.size(); ++i) s.second(t[i], reference[i], output[i]);
  return s.kind();
}

ChannelMetrics channel_metrics(const std::vector<double>& t, const std::vector<double>& reference,
                               const std::vector<double>& output, const std::vector<double>& input,
                               const MetricOptions& options) {
  check_inputs(t, reference, output, &input);
  const bool with_input = !input.empty();
  ChannelMetricsStream s(options, with_input);
  for (std::size_t i = 0; i < t.size(); ++i) s.first(t[i], reference[i], output[i]);
  for (std::size_t i = 0; i < t.size(); ++i) s.second(t[i], reference[i], output[i], with_input ? input[i] : 0.0);
  return s.result();
}

}  // namespace qcd
