#pragma once
/// SPEC §7 metrics of one channel from samples that arrive one at a time and
/// are not kept (issue 19: a run streamed to disk, memory independent of its
/// duration). channel_metrics() (core/metrics.hpp) is this class fed from
/// vectors, so the two give the same bits for the same samples.
///
/// Two passes over the same samples in the same order: several of SPEC §7's
/// quantities need the run's end before they can be measured — the step size
/// Δ = r_f − y₀ (rise crossings, the settling band), a regulated channel's
/// band 2 %·max|e|, the window of the last second, the reference's own
/// tolerance 1e-12·max|r|. The first pass finds those (and validates the
/// samples); the second measures. A simulation supplies the second pass by
/// running again (runs are deterministic); memory is constant either way.
#include <cstddef>
#include <optional>

#include "core/metrics.hpp"

namespace qcd {

class ChannelMetricsStream {
 public:
  /// `with_input`: whether the second pass carries the channel's input (effort, chattering).
  explicit ChannelMetricsStream(const MetricOptions& options = {}, bool with_input = true);

  /// Pass 1, every sample in time order. Throws std::invalid_argument on a
  /// non-finite value or a time that does not increase.
  void first(double t, double reference, double output);
  /// Pass 2, the same samples in the same order (`input` ignored without one).
  /// Throws std::logic_error when it sees more samples than pass 1 or a
  /// different time; std::invalid_argument on a non-finite input.
  void second(double t, double reference, double output, double input = 0.0);
  /// After both passes. Throws std::invalid_argument on fewer than two
  /// samples, std::logic_error when pass 2 saw fewer samples than pass 1.
  ChannelMetrics result() const;
  /// The kind the metrics are computed for (after both passes).
  ReferenceKind kind() const;

  std::size_t samples() const { return n_; }

 private:
  /// SPEC §7 settling, streamed: the last sample outside the band and the one after it.
  struct Settling {
    double band = 0.0;
    bool out = false, pending = false;  ///< some sample was outside; the one after the last such is still to come
    std::size_t last_out = 0;
    double t_out = 0.0, a = 0.0, t_next = 0.0, b = 0.0;
    void add(std::size_t i, double t, double dev);
    std::optional<double> value(std::size_t n) const;
  };
  void start_second_pass();

  MetricOptions options_;
  bool with_input_;
  // Pass 1.
  std::size_t n_ = 0;
  double t0_ = 0.0, t_last_ = 0.0, r_last_ = 0.0, y0_ = 0.0, e_last_ = 0.0;
  double max_abs_r_ = 0.0, min_d_ = 0.0, max_d_ = 0.0;
  double peak_abs_e_ = 0.0, peak_signed_ = 0.0, peak_t_ = 0.0;  ///< first sample of the largest |e|
  // Pass 2.
  bool second_started_ = false;
  std::size_t m_ = 0;
  double tol_ = 0.0, delta_ = 0.0, steady_from_ = 0.0, residual_from_ = 0.0;
  double tp_ = 0.0, ep_ = 0.0, up_ = 0.0, pp_ = 0.0;  ///< the previous sample: t, e, input, progress
  bool settled_reference_ = true;
  double e2_sum_ = 0.0, e_sum_ = 0.0, effort_ = 0.0, variation_ = 0.0, lo_ = 0.0, hi_ = 0.0;
  std::optional<double> t10_, t90_;
  double peak_progress_ = 0.0, peak_progress_t_ = 0.0;
  Settling step_settle_, regulation_settle_;
};

}  // namespace qcd
