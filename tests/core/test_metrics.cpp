// SPEC §7 metrics on signals whose answers are known in closed form (issue 4).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>

#include "core/metrics.hpp"
#include "core/metrics_stream.hpp"

namespace qcd {
namespace {

struct Signals {
  std::vector<double> t, ref, out, u;
};

Signals sample(double duration, double dt, const std::function<double(double)>& ref,
               const std::function<double(double)>& out) {
  Signals s;
  const long n = std::lround(duration / dt);
  for (long k = 0; k <= n; ++k) {
    const double t = k * dt;
    s.t.push_back(t);
    s.ref.push_back(ref(t));
    s.out.push_back(out(t));
  }
  return s;
}

// Linear interpolation of a smooth signal between samples errs by about
// dt²·|y''|/8 in value, i.e. dt²|y''|/(8|y'|) in a crossing time: with
// dt = 1e-3 and the signals below that is < 1e-6 s.
constexpr double kCrossingTol = 1e-6;

TEST(Metrics, FirstOrderStep) {
  const double tau = 0.8;
  const Signals s = sample(12.0, 1e-3, [](double) { return 1.0; },
                           [&](double t) { return 1.0 - std::exp(-t / tau); });
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, {});
  EXPECT_EQ(m.kind, ReferenceKind::step);
  ASSERT_TRUE(m.rise_time && m.settling_time && m.overshoot);
  EXPECT_NEAR(*m.rise_time, tau * std::log(9.0), kCrossingTol);      // 10 % at τ ln(10/9), 90 % at τ ln 10
  EXPECT_NEAR(*m.settling_time, tau * std::log(50.0), kCrossingTol);  // e^{−t/τ} = 0.02
  EXPECT_EQ(*m.overshoot, 0.0);
  EXPECT_FALSE(m.peak_time.has_value());
  // e = e^{−t/τ}: mean over [T−1, T] and RMSE over [0, T] in closed form
  // (trapezoid error O(dt²/τ²) relative).
  const double T = 12.0;
  EXPECT_NEAR(*m.steady_state_error, tau * (std::exp(-(T - 1) / tau) - std::exp(-T / tau)), 1e-10);
  EXPECT_NEAR(*m.rmse, std::sqrt(tau * (1 - std::exp(-2 * T / tau)) / (2 * T)), 1e-7);
  EXPECT_FALSE(m.control_effort.has_value());
  EXPECT_FALSE(m.chattering.has_value());
}

TEST(Metrics, FirstOrderStepDownNonUniformSamples) {
  // A step from 2 to −1 (Δ = −3), sampled on a geometric grid (dt from 1e-4
  // to ~3e-3): the metrics do not depend on the sign or the sampling.
  const double tau = 0.5;
  Signals s;
  double t = 0.0, dt = 1e-4;
  while (t < 8.0) {
    s.t.push_back(t);
    s.ref.push_back(-1.0);
    s.out.push_back(-1.0 + 3.0 * std::exp(-t / tau));
    t += dt;
    dt = std::min(dt * 1.001, 3e-3);
  }
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, {});
  ASSERT_EQ(m.kind, ReferenceKind::step);
  // dt ≤ 3e-3 here: crossing errors ≤ dt²/(8τ) ≈ 2.3e-6 s.
  EXPECT_NEAR(*m.rise_time, tau * std::log(9.0), 3e-6);
  EXPECT_NEAR(*m.settling_time, tau * std::log(50.0), 3e-6);
  EXPECT_EQ(*m.overshoot, 0.0);
}

TEST(Metrics, UnderdampedSecondOrderStep) {
  const double zeta = 0.3, wn = 2.0, step = 2.0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  const auto y = [&](double t) {
    return step * (1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
  };
  const double dt = 1e-3;
  const Signals s = sample(20.0, dt, [&](double) { return step; }, y);
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, {});
  ASSERT_EQ(m.kind, ReferenceKind::step);
  // Textbook: Mp = exp(−ζπ/√(1−ζ²)), t_p = π/ω_d. Sampling the peak misses it
  // by at most dt/2 in time, i.e. by ~ (dt/2)²·|ÿ|/2 in value.
  const double mp = std::exp(-zeta * std::numbers::pi / std::sqrt(1 - zeta * zeta));
  EXPECT_NEAR(*m.overshoot, 100 * mp, 1e-4);
  ASSERT_TRUE(m.peak_time);
  EXPECT_NEAR(*m.peak_time, std::numbers::pi / wd, dt / 2 + 1e-12);
  // Settling: at the returned time the deviation is on the band edge, it is
  // inside afterwards, and it is within the envelope bound
  // e^{−ζωn t}/√(1−ζ²) = 0.02.
  ASSERT_TRUE(m.settling_time);
  const double ts = *m.settling_time;
  EXPECT_NEAR(std::abs(y(ts) - step), 0.02 * step, 1e-6);
  EXPECT_LE(ts, std::log(50.0 / std::sqrt(1 - zeta * zeta)) / (zeta * wn));
  for (double t = ts + 1e-3; t < 20.0; t += 1e-3) ASSERT_LE(std::abs(y(t) - step), 0.02 * step + 1e-9);
  // Rise: the output is at 10 % and 90 % at the ends of the rise interval;
  // the 10 % crossing is the first root of y = 0.1·step, found here by bisection.
  double lo = 0.0, hi = std::numbers::pi / wd;
  for (int i = 0; i < 200; ++i) ((y(0.5 * (lo + hi)) < 0.1 * step) ? lo : hi) = 0.5 * (lo + hi);
  const double t10 = lo;
  lo = 0.0, hi = std::numbers::pi / wd;
  for (int i = 0; i < 200; ++i) ((y(0.5 * (lo + hi)) < 0.9 * step) ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_NEAR(*m.rise_time, lo - t10, kCrossingTol);
}

TEST(Metrics, RmseAndSteadyStateErrorOfASine) {
  // e = A sin(ωt) over whole periods: RMSE = A/√2; mean over the last 1 s
  // = A(cos ω(T−1) − cos ωT)/ω. The reference is a sine too, so no step metrics.
  const double A = 0.7, w = 2 * std::numbers::pi / 2.5, T = 25.0;
  const Signals s = sample(T, 1e-3, [](double t) { return std::sin(0.5 * t); },
                           [&](double t) { return std::sin(0.5 * t) - A * std::sin(w * t); });
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, {});
  EXPECT_EQ(m.kind, ReferenceKind::tracking);
  EXPECT_NEAR(*m.rmse, A / std::sqrt(2.0), 1e-7);
  // Trapezoid error over the 1 s window: dt²/12·max|ë| = 1e-6/12·Aω² ≈ 4e-7.
  EXPECT_NEAR(*m.steady_state_error, A * (std::cos(w * (T - 1)) - std::cos(w * T)) / w, 1e-6);
  EXPECT_FALSE(m.rise_time || m.overshoot || m.settling_time);
}

TEST(Metrics, EffortOfAConstantAndOfAHeldSignal) {
  Signals s = sample(4.0, 1e-3, [](double) { return 0.0; }, [](double) { return 0.0; });
  s.u.assign(s.t.size(), -3.0);
  EXPECT_NEAR(*channel_metrics(s.t, s.ref, s.out, s.u).control_effort, 9.0 * 4.0, 1e-11);
  EXPECT_EQ(*channel_metrics(s.t, s.ref, s.out, s.u).chattering, 0.0);
  // Zero-order hold: u_k = k held over [t_k, t_{k+1}) on an uneven grid:
  // ∫u² = Σ k² Δt_k, here with Δt = 1, 2, 3 → 0·1 + 1·2 + 4·3 = 14.
  const std::vector<double> t{0, 1, 3, 6}, zero(4, 0.0), u{0, 1, 2, 3};
  EXPECT_NEAR(*channel_metrics(t, zero, zero, u).control_effort, 14.0, 1e-15);
}

TEST(Metrics, ChatteringOfASquareWave) {
  // ±A at f Hz: 2f jumps of 2A per second, total variation 4Af per second.
  const double A = 2.0, f = 5.0;
  const double dt = 1e-3;
  Signals s = sample(1.0, dt, [](double) { return 0.0; }, [](double) { return 0.0; });
  for (std::size_t k = 0; k < s.t.size(); ++k) s.u.push_back(((k / 100) % 2 == 0) ? A : -A);  // half period 0.1 s
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, s.u);
  EXPECT_NEAR(*m.chattering, 4 * A * f, 1e-12);
  EXPECT_NEAR(*m.control_effort, A * A * 1.0, 1e-12);
}

TEST(Metrics, ZeroReferenceChannel) {
  // ψ(t) = −a t e^{−t/τ} with reference 0: peak |e| = aτ/e at t = τ, signed −aτ/e.
  const double a = 0.4, tau = 0.6;
  const auto y = [&](double t) { return -a * t * std::exp(-t / tau); };
  const Signals s = sample(15.0, 1e-3, [](double) { return 0.0; }, y);
  MetricOptions opt;
  const ChannelMetrics m = channel_metrics(s.t, s.ref, s.out, {}, opt);
  ASSERT_EQ(m.kind, ReferenceKind::regulation);
  EXPECT_FALSE(m.rise_time.has_value());
  const double peak = a * tau / std::exp(1.0);
  EXPECT_NEAR(*m.overshoot, peak, 1e-7);
  EXPECT_NEAR(*m.signed_peak_deviation, -peak, 1e-7);
  EXPECT_NEAR(*m.peak_time, tau, 1e-3);
  // Default band: 2 % of the peak; absolute: 2 % of regulation_scale = 1 (0.02 rad).
  // The late root of a t e^{−t/τ} = band, by bisection on (τ, 15).
  const auto late_root = [&](double band) {
    double lo = tau, hi = 15.0;
    for (int i = 0; i < 200; ++i) ((std::abs(y(0.5 * (lo + hi))) > band) ? lo : hi) = 0.5 * (lo + hi);
    return lo;
  };
  EXPECT_NEAR(*m.settling_time, late_root(0.02 * peak), 1e-6);
  opt.regulation_scale = 1.0;
  EXPECT_NEAR(*channel_metrics(s.t, s.ref, s.out, {}, opt).settling_time, late_root(0.02), 1e-6);
}

TEST(Metrics, ClassificationAndNulls) {
  // A smoothed step (monotone, constant over the last second) is a step; a
  // helix coordinate is tracking; a run that does not settle gives null.
  const auto smooth = [](double t) {
    const double s = std::min(t / 2.0, 1.0);
    return s * s * s * (10 - 15 * s + 6 * s * s);
  };
  const Signals step = sample(6.0, 1e-2, smooth, smooth);
  EXPECT_EQ(classify_reference(step.t, step.ref, step.out), ReferenceKind::step);
  const Signals helix = sample(6.0, 1e-2, [](double t) { return std::cos(0.5 * t); }, [](double) { return 0.0; });
  EXPECT_EQ(classify_reference(helix.t, helix.ref, helix.out), ReferenceKind::tracking);
  const Signals slow = sample(3.0, 1e-2, [](double) { return 1.0; }, [](double t) { return 1 - std::exp(-t); });
  const ChannelMetrics m = channel_metrics(slow.t, slow.ref, slow.out, {});
  EXPECT_TRUE(m.rise_time.has_value());   // 10 % → 90 % within 3 s (2.2 s)
  EXPECT_FALSE(m.settling_time.has_value());  // e^{−3} = 5 % > 2 % at the end
  MetricOptions forced;
  forced.kind = ReferenceKind::tracking;
  EXPECT_FALSE(channel_metrics(slow.t, slow.ref, slow.out, {}, forced).rise_time.has_value());
}

TEST(Metrics, RejectsBadSignals) {
  const std::vector<double> t{0, 1, 2}, v{0, 0, 0};
  EXPECT_THROW(channel_metrics({0.0}, {0.0}, {0.0}, {}), std::invalid_argument);
  EXPECT_THROW(channel_metrics(t, {0, 0}, v, {}), std::invalid_argument);
  EXPECT_THROW(channel_metrics(t, v, v, {1, 2}), std::invalid_argument);
  EXPECT_THROW(channel_metrics({0, 1, 1}, v, v, {}), std::invalid_argument);
  EXPECT_THROW(channel_metrics(t, v, {0, NAN, 0}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace qcd

namespace qcd {
namespace {

// Residual oscillation (issue 15): peak-to-peak of e over the last 3 s. A
// settled step with a 0.05 m, 2 Hz limit cycle on top gives 2·0.05 = 0.1 m
// (the samples hit the sine's peaks at dt = 1e-3: 2 Hz has a period of 500
// samples); a first-order step decaying with τ = 0.8 s gives
// e(12 − 3) − e(12) = e^{−9/τ} − e^{−12/τ}.
TEST(Metrics, ResidualOscillationIsPeakToPeakOverTheLastThreeSeconds) {
  const Signals cyc = sample(15.0, 1e-3, [](double) { return 1.0; }, [](double t) {
    return 1.0 - std::exp(-t) + 0.05 * std::sin(2.0 * std::numbers::pi * 2.0 * t);
  });
  const ChannelMetrics m = channel_metrics(cyc.t, cyc.ref, cyc.out, {});
  ASSERT_TRUE(m.residual_oscillation.has_value());
  // the exponential still moves by e^{−12} − e^{−15} ≈ 5.8e-6 over the window
  EXPECT_NEAR(*m.residual_oscillation, 0.1, 1e-5);
  // ±0.05 m never fits the 2 % band: the last exit is in the last period (0.5 s)
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_GT(*m.settling_time, 14.5);
  const double tau = 0.8;
  const Signals dec = sample(12.0, 1e-3, [](double) { return 1.0; }, [&](double t) { return 1.0 - std::exp(-t / tau); });
  const ChannelMetrics d = channel_metrics(dec.t, dec.ref, dec.out, {});
  EXPECT_NEAR(*d.residual_oscillation, std::exp(-9.0 / tau) - std::exp(-12.0 / tau), 1e-15);
}

}  // namespace
}  // namespace qcd

namespace qcd {
namespace {

// The streamed metrics (core/metrics_stream.hpp) need the same samples twice;
// a second pass that is not the first is a programming error, said as such.
TEST(Metrics, StreamRefusesASecondPassThatIsNotTheFirst) {
  ChannelMetricsStream s;
  for (int i = 0; i < 3; ++i) s.first(i * 0.1, 1.0, 0.5 * i);
  s.second(0.0, 1.0, 0.0, 0.0);
  EXPECT_THROW(s.result(), std::logic_error);  // two of three samples missing
  s.second(0.1, 1.0, 0.5, 0.0);
  EXPECT_THROW(s.second(0.25, 1.0, 1.0, 0.0), std::logic_error);  // ends at another time
  ChannelMetricsStream t;
  EXPECT_THROW(t.first(std::nan(""), 1.0, 0.0), std::invalid_argument);
  t.first(0.0, 1.0, 0.0);
  EXPECT_THROW(t.first(0.0, 1.0, 0.0), std::invalid_argument);  // time does not increase
  t.first(0.1, 1.0, 0.0);
  t.second(0.0, 1.0, 0.0, 0.0);
  t.second(0.1, 1.0, 0.0, 0.0);
  EXPECT_THROW(t.second(0.2, 1.0, 0.0, 0.0), std::logic_error);  // more than the first pass
}

}  // namespace
}  // namespace qcd
