#pragma once
/// Performance metrics of SPEC §7 (the seed's Tables 3 and 4), per channel,
/// from sampled signals. Samples need not be uniform in time.
///
/// Definitions (e = reference − output, the tracking error of SPEC §5):
///  - The kind of a channel decides which metrics exist (ReferenceKind):
///    * step: the reference is monotone over the run and constant, at r_f,
///      over at least the last `steady_window`; the step runs from the initial
///      output y₀ = output(0) to r_f, size Δ = r_f − y₀ (|Δ| > min_step).
///      (A step at t = 0 has reference r_f at every sample; y₀ is where the
///      vehicle starts.)
///      rise_time: from the first time the output reaches y₀ + 0.1Δ to the first
///      time it reaches y₀ + 0.9Δ (linear interpolation between samples);
///      overshoot: percent of |Δ|, 100·max(0, max_t (y − r_f)/Δ);
///      peak_time: when that peak occurs;
///      settling_time: the last time |y − r_f| leaves the band settle_band·|Δ|,
///      counted from t = 0 (0 if it never leaves it, null if it is outside at
///      the end).
///    * regulation: the reference is a set point the channel must hold (in
///      automatic mode: a reference identically 0, like ψ in T1). rise_time is
///      null; overshoot is the peak absolute deviation max|e| in the channel's
///      units (rad for angles); signed_peak_deviation is the output − reference
///      at that instant (the seed's Table 3 prints signed values);
///      settling_time: the last time |e| leaves the band settle_band·S, where
///      S = regulation_scale if it is > 0 (an absolute scale in the channel's
///      units, e.g. the largest translational step, 1 m for T1, giving 0.02 rad),
///      otherwise S = max|e| (2 % of the channel's own peak excursion, the
///      analogue of 2 % of the step).
///    * tracking: anything else (the helix): rise, overshoot and settling null.
///  - For every kind: steady_state_error = time average of e over the last
///    steady_window (signed); residual_oscillation = max e − min e over the
///    samples in the last residual_window (3 s), which makes a limit cycle
///    visible where the mean error is small; rmse = sqrt((1/T)∫e² dt) over the whole run
///    (trapezoid rule); control_effort = ∫u² dt and chattering = Σ|u_{k+1} − u_k|
///    divided by the run's duration (total variation per second). The input is
///    the zero-order-hold command: u_k holds over [t_k, t_{k+1}), so the effort
///    is Σ u_k²(t_{k+1} − t_k), exact for the held signal. Both are null when
///    no input samples are given.
#include <optional>
#include <vector>

namespace qcd {

enum class ReferenceKind { automatic, step, regulation, tracking };

struct MetricOptions {
  double settle_band = 0.02;    ///< settling band, fraction of the step (SPEC §7: 2 %)
  double steady_window = 1.0;   ///< s, window of the steady-state error (SPEC §7: last 1 s)
  double residual_window = 3.0; ///< s, window of the residual oscillation (peak-to-peak of e)
  double regulation_scale = 0.0;  ///< > 0: absolute scale S of a regulation channel's band; 0: its peak |e|
  double min_step = 1e-6;       ///< smallest |Δ| (channel units) that counts as a step in automatic mode
  ReferenceKind kind = ReferenceKind::automatic;
};

struct ChannelMetrics {
  std::optional<double> rise_time, overshoot, settling_time, steady_state_error, rmse, control_effort, chattering;
  std::optional<double> residual_oscillation;   ///< peak-to-peak of e over the last residual_window
  std::optional<double> peak_time;              ///< s, when the overshoot's peak occurs (step and regulation)
  std::optional<double> signed_peak_deviation;  ///< regulation: output − reference at the peak of |e|
  ReferenceKind kind = ReferenceKind::tracking;  ///< the kind the metrics were computed for
};

/// SPEC §7 metrics of one channel. `reference` and `output` are sampled at
/// `t` (strictly increasing); `input` is the channel's control signal at the
/// same instants, or empty. Throws std::invalid_argument on fewer than two
/// samples, mismatched lengths, non-increasing times or non-finite values.
ChannelMetrics channel_metrics(const std::vector<double>& t, const std::vector<double>& reference,
                               const std::vector<double>& output, const std::vector<double>& input,
                               const MetricOptions& options = {});

/// The kind channel_metrics() uses for these signals under `options`.
ReferenceKind classify_reference(const std::vector<double>& t, const std::vector<double>& reference,
                                 const std::vector<double>& output, const MetricOptions& options = {});

}  // namespace qcd
