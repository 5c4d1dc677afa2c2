// Disturbance generators of SPEC §3 against their formulas, their statistics
// and, for the Dryden turbulence, its analytic spectrum (issue 4).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "core/disturbance_model.hpp"
#include "core/euler_model.hpp"
#include "core/open_loop.hpp"
#include "core/simulate.hpp"

namespace qcd {

// Every member must compile for the Jet scalar design differentiates with.
template class DisturbanceModel<double>;
template class DisturbanceModel<ceres::Jet<double, 3>>;

namespace {

constexpr double kPi = std::numbers::pi;

DisturbanceOptions quiet() {
  DisturbanceOptions o;
  o.aero_amplitude = 0.0;
  o.sensor_amplitude = 0.0;
  o.external_scale = 0.0;
  return o;
}

PlantVec<double> hover_state() { return PlantVec<double>::Zero(); }

TEST(Disturbances, AerodynamicTermIsASineOnEveryChannel) {
  DisturbanceOptions o = quiet();
  o.aero_amplitude = 0.6;
  const DisturbanceModel<double> model(o, paper_params());
  for (double t : {0.0, 0.3, 1.7, 12.0}) {
    const Vec6<double> d = model(t, hover_state());
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(d(c), 0.6 * std::sin(2 * t), 1e-15);
  }
}

TEST(Disturbances, ExternalTermMatchesSpecFormulas) {
  DisturbanceOptions o = quiet();
  o.external_scale = 0.1;
  const DisturbanceModel<double> model(o, paper_params());
  for (double t : {0.0, 0.75, 1.5, 3.0, 6.0, 10.2}) {
    const Vec6<double> d = model(t, hover_state());
    // SPEC §3, written out: rotational 7 + 2cos(2πt/3), yaw 5 + 2cos(πt/2),
    // translational 18 + 4cos(πt/6), z downward.
    EXPECT_NEAR(d(kChPhi), 0.1 * (7 + 2 * std::cos(2 * kPi * t / 3)), 1e-14);
    EXPECT_NEAR(d(kChTheta), 0.1 * (7 + 2 * std::cos(2 * kPi * t / 3)), 1e-14);
    EXPECT_NEAR(d(kChPsi), 0.1 * (5 + 2 * std::cos(kPi * t / 2)), 1e-14);
    EXPECT_NEAR(d(kChZ), -0.1 * (18 + 4 * std::cos(kPi * t / 6)), 1e-14);
    EXPECT_NEAR(d(kChX), 0.1 * (18 + 4 * std::cos(kPi * t / 6)), 1e-14);
    EXPECT_NEAR(d(kChY), 0.1 * (18 + 4 * std::cos(kPi * t / 6)), 1e-14);
  }
}

TEST(Disturbances, PhasesShiftThePeriodicTermsInTime) {
  // φ_ext shifts the fundamental πt/6, so the whole external term is the
  // seed's at t + 6φ/π; φ_ae is the phase of sin(2t), the seed's at t + φ/2.
  DisturbanceOptions shifted = quiet();
  shifted.external_scale = 0.3;
  shifted.external_phase = 0.7;
  DisturbanceOptions ext = shifted;
  ext.external_phase = 0.0;
  const DisturbanceModel<double> a(shifted, paper_params()), b(ext, paper_params());
  DisturbanceOptions aero_shifted = quiet();
  aero_shifted.aero_amplitude = 0.8;
  aero_shifted.aero_phase = -1.1;
  DisturbanceOptions aero = aero_shifted;
  aero.aero_phase = 0.0;
  const DisturbanceModel<double> c(aero_shifted, paper_params()), d(aero, paper_params());
  for (double t : {0.0, 0.75, 2.9, 6.0, 10.2}) {
    const Vec6<double> da = a(t, hover_state()), db = b(t + 6.0 * 0.7 / kPi, hover_state());
    const Vec6<double> dc = c(t, hover_state()), dd = d(t - 1.1 / 2.0, hover_state());
    for (int ch = 0; ch < 6; ++ch) {
      EXPECT_NEAR(da(ch), db(ch), 1e-13) << "t = " << t << ", channel " << ch;
      EXPECT_NEAR(dc(ch), dd(ch), 1e-14) << "t = " << t << ", channel " << ch;
    }
    // The templated formula the bounds and the search use agrees with the model.
    const Vec6<double> f = external_disturbance<double>(t, 0.3, 0.7);
    for (int ch = 0; ch < 6; ++ch) EXPECT_NEAR(f(ch), da(ch), 1e-13);
  }
}

TEST(Disturbances, SensorTermIsUniformIndependentAndHeldPerPeriod) {
  DisturbanceOptions o = quiet();
  o.sensor_amplitude = 0.5;
  DisturbanceModel<double> model(o, paper_params());
  const int n = 40000;
  const double dt = 1e-3;
  Vec6<double> sum = Vec6<double>::Zero(), sum2 = Vec6<double>::Zero();
  Eigen::Matrix<double, 6, 6> cross = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 0; k < n; ++k) {
    model.begin_period(k * dt);
    const Vec6<double> r = model(k * dt, hover_state());
    // Held over the period: every RK stage sees the same draw.
    ASSERT_EQ(r, model(k * dt + dt / 2, hover_state()));
    ASSERT_EQ(r, model.sensor_term());
    for (int c = 0; c < 6; ++c) {
      ASSERT_GE(r(c), 0.0);
      ASSERT_LT(r(c), 0.5);
    }
    sum += r;
    sum2 += r.cwiseProduct(r);
    cross += (r.array() - 0.25).matrix() * (r.array() - 0.25).matrix().transpose();
  }
  // U[0, A): mean A/2, variance A²/12; 5σ statistical tolerances.
  const double var = 0.25 / 12;
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(sum(c) / n, 0.25, 5 * std::sqrt(var / n));
    EXPECT_NEAR(sum2(c) / n - std::pow(sum(c) / n, 2), var, 5 * var * std::sqrt(0.8 / n));  // std of s² = σ²√(0.8/n) for a uniform
    for (int j = 0; j < c; ++j) EXPECT_NEAR(cross(c, j) / n / var, 0.0, 5 / std::sqrt(n)) << c << "," << j;
  }
}

TEST(Disturbances, MeasurementNoiseIsGaussianWithItsSigma) {
  DisturbanceOptions o = quiet();
  o.measurement_sigma[kX] = 0.1;
  o.measurement_sigma[kPhiDot] = 0.02;
  DisturbanceModel<double> model(o, paper_params());
  Vec12<double> x;
  for (int i = 0; i < 12; ++i) x(i) = 0.1 * i;
  const int n = 50000;
  double sum = 0, sum2 = 0, sum4 = 0;
  int within_one_sigma = 0;
  for (int k = 0; k < n; ++k) {
    const Vec12<double> y = model.measure(x);
    for (int i = 0; i < 12; ++i)
      if (i != kX && i != kPhiDot) {
        ASSERT_EQ(y(i), x(i));
      }
    const double z = (y(kX) - x(kX)) / 0.1;
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
    within_one_sigma += std::abs(z) < 1.0;
  }
  EXPECT_NEAR(sum / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum4 / n, 3.0, 5 * std::sqrt(96.0 / n));  // E z⁴ = 3, Var z⁴ = 105 − 9
  const double p1 = std::erf(1 / std::sqrt(2.0));      // P(|z| < 1) = 0.6827
  EXPECT_NEAR(static_cast<double>(within_one_sigma) / n, p1, 5 * std::sqrt(p1 * (1 - p1) / n));
}

// The random draws of a run: sensor terms, measurement noise, turbulence.
std::vector<double> draws(std::uint64_t seed) {
  DisturbanceOptions o;
  o.seed = seed;
  o.measurement_sigma.fill(0.01);
  o.dryden.enabled = true;
  DisturbanceModel<double> model(o, paper_params());
  std::vector<double> out;
  for (int k = 0; k < 200; ++k) {
    model.begin_period(k * 1e-3);
    for (int c = 0; c < 6; ++c) out.push_back(model.sensor_term()(c));
    const Vec12<double> y = model.measure(Vec12<double>::Zero());
    out.insert(out.end(), y.data(), y.data() + 12);
    const Vec3<double> w = model.turbulence();
    out.insert(out.end(), w.data(), w.data() + 3);
  }
  return out;
}

TEST(Disturbances, SeededDeterminism) {
  const std::vector<double> a = draws(42), b = draws(42), c = draws(43);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "draw " << i;  // bit-identical
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == c[i];
  EXPECT_EQ(same, 0u);
  // The transforms are ours, from the standard-specified engine: the first
  // uniform of stream (seed, k) is the engine's first output / 2^64 to 53 bits.
  SeededRandom r(7, 1), raw(7, 1);
  EXPECT_EQ(r.uniform(), static_cast<double>(raw.raw() >> 11) * 0x1.0p-53);
  // std::mt19937_64's 10000th output for the default seed is fixed by the
  // C++ standard ([rand.predef]): the engine we rely on is that one.
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ULL);
}

TEST(Disturbances, SourcesUseIndependentStreams) {
  // Switching measurement noise on does not change the `rand` sequence.
  DisturbanceOptions a, b;
  b.measurement_sigma.fill(0.3);
  DisturbanceModel<double> ma(a, paper_params()), mb(b, paper_params());
  for (int k = 0; k < 50; ++k) {
    ma.begin_period(k * 1e-3);
    mb.begin_period(k * 1e-3);
    mb.measure(Vec12<double>::Zero());
    ASSERT_EQ(ma.sensor_term(), mb.sensor_term());
  }
}

TEST(Disturbances, GustPeakSpeedAndTiming) {
  DisturbanceOptions o = quiet();
  o.gust.enabled = true;  // 3 m/s along +x+y from 8 s, 1 s ramp (SPEC §3)
  const DisturbanceModel<double> model(o, paper_params());
  const auto speed = [&](double t) { return model.wind_velocity(t).norm(); };
  EXPECT_EQ(speed(0.0), 0.0);
  EXPECT_EQ(speed(8.0), 0.0);
  EXPECT_GT(speed(8.0 + 1e-6), 0.0);
  EXPECT_NEAR(speed(8.5), 1.5, 1e-15);  // half way up the 1−cos
  EXPECT_NEAR(speed(9.0), 3.0, 1e-15);
  EXPECT_NEAR(speed(30.0), 3.0, 1e-15);
  double peak = 0.0;
  for (double t = 0.0; t < 20.0; t += 1e-3) peak = std::max(peak, speed(t));
  EXPECT_NEAR(peak, 3.0, 1e-15);
  for (double t : {8.1, 8.37, 8.8}) EXPECT_NEAR(speed(t), 1.5 * (1 - std::cos(kPi * (t - 8.0))), 1e-14);
  const Vec3<double> w = model.wind_velocity(10.0);
  EXPECT_NEAR(w.x(), 3.0 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(w.y(), 3.0 / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(w.z(), 0.0);
}

TEST(Disturbances, GustActsAsDragOnTheRelativeVelocity) {
  DisturbanceOptions o = quiet();
  o.gust.enabled = true;
  o.gust.drag = 0.3;
  const QuadParams p = paper_params();
  const DisturbanceModel<double> model(o, p);
  PlantVec<double> s = hover_state();
  s(kXDot) = 0.4;
  s(kYDot) = -1.0;
  s(kZDot) = 0.2;
  const double t = 12.0, w = 3.0 / std::sqrt(2.0);
  const Vec6<double> d = model(t, s);
  EXPECT_NEAR(d(kChX), 0.3 * (w - 0.4) / p.m, 1e-15);
  EXPECT_NEAR(d(kChY), 0.3 * (w + 1.0) / p.m, 1e-15);
  EXPECT_NEAR(d(kChZ), 0.3 * (0.0 - 0.2) / p.m, 1e-15);
  EXPECT_EQ(d(kChPhi), 0.0);  // c_wm = 0 by default
  // Without a wind source there is no drag.
  o.gust.enabled = false;
  EXPECT_EQ(DisturbanceModel<double>(o, p)(t, s), Vec6<double>::Zero());
}

TEST(Disturbances, DragInsideSimulateGivesTheFirstOrderVelocityResponse) {
  // Level hover thrust, a wind of 3 m/s along +x+y blowing from before t = 0
  // (a gust that started at −1 s):
  // ẍ = c_w(w_x − ẋ)/m, so ẋ(t) = w_x(1 − e^{−c_w t/m}) and
  // x(t) = w_x(t − (m/c_w)(1 − e^{−c_w t/m})); z and the attitude stay put.
  DisturbanceOptions o = quiet();
  o.gust.enabled = true;
  o.gust.start = -1.0;
  o.gust.ramp = 0.5;
  const QuadParams p = paper_params();
  DisturbanceModel<double> model(o, p);
  OpenLoopInputs<double> hover(Vec4<double>(p.m * p.g, 0, 0, 0));
  SimOptions sim;
  sim.duration = 5.0;
  PlantVec<double> last = PlantVec<double>::Zero();
  const SimResult r = simulate(p, sim, Vec12<double>::Zero().eval(), hover, model,
                               [&](const StepView<double>& v) { last = v.state; });
  ASSERT_EQ(r.status, SimStatus::ok);
  const double wx = 3.0 / std::sqrt(2.0), k = o.gust.drag / p.m, T = 5.0;
  // RK4 at 1 ms: local error ~ (k h)^5 — far below 1e-12 here.
  EXPECT_NEAR(last(kXDot), wx * (1 - std::exp(-k * T)), 1e-10);
  EXPECT_NEAR(last(kYDot), wx * (1 - std::exp(-k * T)), 1e-10);
  EXPECT_NEAR(last(kX), wx * (T - (1 - std::exp(-k * T)) / k), 1e-9);
  EXPECT_NEAR(last(kZ), 0.0, 1e-12);
  EXPECT_EQ(last(kPhi), 0.0);
}

TEST(Disturbances, WindMomentTiltsTheThrustDownwind) {
  // The moment c_wm (ẑ × r): a wind along +x raises θ; at hover thrust, θ > 0
  // accelerates the vehicle along +x (SPEC §2) — downwind, like the drag.
  DisturbanceOptions o = quiet();
  o.gust.enabled = true;
  o.gust.direction = Vec3<double>(1, 0, 0);
  o.gust.moment = 0.02;
  const QuadParams p = paper_params();
  const DisturbanceModel<double> model(o, p);
  const Vec4<double> hover(p.m * p.g, 0, 0, 0);
  for (double psi : {0.0, kPi / 2, 2.0}) {
    PlantVec<double> s = hover_state();
    s(kPsi) = psi;
    const Vec6<double> d = model(12.0, s);
    // r = (3, 0, 0) rotated into the yaw frame: forward 3cosψ, left −3sinψ.
    EXPECT_NEAR(d(kChTheta), 0.02 * 3 * std::cos(psi) / p.Jyy, 1e-12);
    EXPECT_NEAR(d(kChPhi), 0.02 * 3 * std::sin(psi) / p.Jxx, 1e-12);
    // A small tilt in the direction of the moment's angular acceleration
    // accelerates the vehicle along +x.
    Vec12<double> x = Vec12<double>::Zero();
    x(kPsi) = psi;
    x(kPhi) = 1e-3 * d(kChPhi);
    x(kTheta) = 1e-3 * d(kChTheta);
    const Vec12<double> dx = euler_derivative<double, double>(p, x, hover, 0.0, Vec6<double>::Zero());
    EXPECT_GT(dx(kXDot), 0.0) << "psi = " << psi;
    EXPECT_NEAR(dx(kYDot), 0.0, 1e-4 * std::abs(dx(kXDot)));  // O(tilt²) relative << "psi = " << psi;
  }
}

TEST(Disturbances, JetDerivativesOfTheDrag) {
  using J = ceres::Jet<double, 3>;
  DisturbanceOptions o = quiet();
  o.gust.enabled = true;
  o.gust.moment = 0.01;
  QuadParamsTpl<J> p = paper_params().cast<J>();
  p.m = J(1.12, 2);  // differentiate with respect to the mass too
  const DisturbanceModel<J> model(o, p);
  PlantVec<J> s = PlantVec<J>::Zero();
  s(kXDot) = J(0.5, 0);
  s(kPsi) = J(0.0, 1);
  const Vec6<J> d = model(12.0, s);
  const double w = 3.0 / std::sqrt(2.0);
  EXPECT_NEAR(d(kChX).v[0], -0.3 / 1.12, 1e-15);                  // ∂d_x/∂ẋ = −c_w/m
  EXPECT_NEAR(d(kChX).v[2], -0.3 * (w - 0.5) / (1.12 * 1.12), 1e-15);  // ∂d_x/∂m
  // ∂d_θ/∂ψ = c_wm (−sψ r_x + cψ r_y)/Jyy = c_wm r_y / Jyy at ψ = 0.
  EXPECT_NEAR(d(kChTheta).v[1], 0.01 * w / 0.0119, 1e-12);
}

TEST(Disturbances, OptionsValidation) {
  std::string error;
  EXPECT_TRUE(DisturbanceOptions().is_valid(&error)) << error;
  DisturbanceOptions o;
  o.sensor_amplitude = -1;
  o.gust.ramp = 0;
  o.measurement_sigma[kZ] = NAN;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("sensor_amplitude"), std::string::npos);
  EXPECT_NE(error.find("gust.ramp"), std::string::npos);
  EXPECT_NE(error.find("measurement_sigma of z"), std::string::npos);
  EXPECT_THROW(DisturbanceModel<double>(o, paper_params()), std::invalid_argument);
  DisturbanceOptions d;
  d.dryden.enabled = true;
  d.dryden.altitude = 400;
  EXPECT_FALSE(d.is_valid(&error));
  EXPECT_NE(error.find("dryden.altitude"), std::string::npos);
}

TEST(Dryden, LowAltitudeParameters) {
  // MIL-HDBK-1797 at h = 10 m = 32.81 ft, W20 = 3 m/s, written out here.
  const double h = 10.0 / 0.3048;
  const DrydenParameters p = dryden_low_altitude(10.0, 3.0, 5.0);
  EXPECT_NEAR(p.sigma_w, 0.3, 1e-15);
  EXPECT_NEAR(p.sigma_u, 0.3 / std::pow(0.177 + 0.000823 * h, 0.4), 1e-15);
  EXPECT_NEAR(p.L_u, 0.3048 * h / std::pow(0.177 + 0.000823 * h, 1.2), 1e-12);
  EXPECT_NEAR(p.L_v, p.L_u / 2, 1e-15);
  EXPECT_NEAR(p.L_w, 5.0, 1e-12);  // 2 L_w = h
  // σ_u/σ_w ≈ 1.89 and L_u ≈ 67 m at this height.
  EXPECT_NEAR(p.sigma_u / p.sigma_w, 1.887, 2e-3);
  EXPECT_NEAR(p.L_u, 67.3, 0.1);
  // The spectra integrate to σ²: ∫₀^∞ Φ dω by the substitution ω = tan θ·V/L.
  for (int c = 0; c < 3; ++c) {
    const double L = c == 0 ? p.L_u : (c == 1 ? p.L_v : p.L_w);
    const double sigma = c == 0 ? p.sigma_u : (c == 1 ? p.sigma_v : p.sigma_w);
    double sum = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double th = (i + 0.5) * (kPi / 2) / n;
      const double w = std::tan(th) * p.airspeed / L;
      sum += dryden_psd(p, c, w) * p.airspeed / L / std::pow(std::cos(th), 2) * (kPi / 2) / n;
    }
    EXPECT_NEAR(sum, sigma * sigma, 1e-6 * sigma * sigma) << "component " << c;
  }
}

// In-place radix-2 FFT.
void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const std::complex<double> wl = std::polar(1.0, -2 * kPi / static_cast<double>(len));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

// Welch estimate, Hann window, 50 % overlap: one-sided PSD per Hz.
std::vector<double> welch(const std::vector<double>& x, std::size_t seg, double fs) {
  std::vector<double> w(seg), psd(seg / 2 + 1, 0.0);
  double w2 = 0.0;
  for (std::size_t i = 0; i < seg; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(i) / static_cast<double>(seg));
    w2 += w[i] * w[i];
  }
  int count = 0;
  std::vector<std::complex<double>> buf(seg);
  for (std::size_t start = 0; start + seg <= x.size(); start += seg / 2, ++count) {
    for (std::size_t i = 0; i < seg; ++i) buf[i] = w[i] * x[start + i];
    fft(buf);
    for (std::size_t k = 0; k <= seg / 2; ++k) psd[k] += std::norm(buf[k]);
  }
  for (std::size_t k = 0; k <= seg / 2; ++k) psd[k] *= (k == 0 || k == seg / 2 ? 1.0 : 2.0) / (fs * w2 * count);
  return psd;
}

TEST(Dryden, SpectrumMatchesTheAnalyticPsd) {
  // h = 5 m, W20 = 10 m/s (σ_w = 1 m/s), V = 10 m/s: time scales
  // L_u/V ≈ 3.7 s, 2L_w/V = 0.5 s. Sampled every 0.05 s (the filters are
  // discretised exactly for any step), 2^19 samples ≈ 7.3 h of flight.
  DisturbanceOptions o = quiet();
  o.dryden.enabled = true;
  o.dryden.altitude = 5.0;
  o.dryden.wind_at_6m = 10.0;
  o.dryden.airspeed = 10.0;
  o.dryden.direction = Vec3<double>(1, 0, 0);
  o.seed = 2024;
  DisturbanceModel<double> model(o, paper_params());
  const DrydenParameters p = o.dryden.parameters();
  const double dt = 0.05, fs = 1 / dt;
  const std::size_t n = std::size_t{1} << 19;
  std::array<std::vector<double>, 3> x;
  for (std::size_t k = 0; k < n; ++k) {
    model.begin_period(static_cast<double>(k) * dt);
    const Vec3<double> turb = model.turbulence();
    for (int c = 0; c < 3; ++c) x[c].push_back(turb(c));
    // In the world frame with the mean wind along +x: u → x, v → y, w → z.
    if (k == 100) {
      ASSERT_NEAR((model.wind_velocity(0.0) - turb).norm(), 0.0, 1e-15);
    }
  }
  const std::array<double, 3> sigma{p.sigma_u, p.sigma_v, p.sigma_w};
  const std::array<double, 3> length{p.L_u, p.L_v, p.L_w};
  const std::size_t seg = 4096;
  const double df = fs / seg;
  for (int c = 0; c < 3; ++c) {
    // Stationary from the first sample: variance σ² (≈ 3600 correlation times: 2.4 % std error).
    double mean = 0, var = 0;
    for (double v : x[c]) mean += v;
    mean /= n;
    for (double v : x[c]) var += (v - mean) * (v - mean);
    var /= n;
    EXPECT_NEAR(var, sigma[c] * sigma[c], 0.1 * sigma[c] * sigma[c]) << "component " << c;
    if (c == 0) {
      // First-order u filter: lag-one autocorrelation e^{−V dt/L_u} (AR(1) std error ~2e-4).
      double r1 = 0;
      for (std::size_t k = 1; k < n; ++k) r1 += (x[c][k] - mean) * (x[c][k - 1] - mean);
      EXPECT_NEAR(r1 / (n - 1) / var, std::exp(-p.airspeed * dt / p.L_u), 1.5e-3);
    } else {
      // Lateral/vertical: the Dryden correlation (1 − ξ/(2L'))e^{−ξ/L'} with
      // ξ = Vτ and L' = 2L (MIL-F-8785C's length), the Fourier pair of Φ_v.
      // Estimation std ≈ sqrt(2·τ_c/(N dt)): ≈ 0.017 for v (τ_c ≈ 3.7 s), 0.006 for w.
      const double Lp = 2 * length[c];
      const double tol = c == 1 ? 0.085 : 0.03;
      for (std::size_t lag : {1u, 5u, 20u, 60u}) {
        double r = 0;
        for (std::size_t k = lag; k < n; ++k) r += (x[c][k] - mean) * (x[c][k - lag] - mean);
        const double xi = p.airspeed * dt * static_cast<double>(lag);
        EXPECT_NEAR(r / (n - lag) / (sigma[c] * sigma[c]), (1 - xi / (2 * Lp)) * std::exp(-xi / Lp), tol)
            << "component " << c << ", lag " << lag;
      }
    }
    // Welch vs the analytic one-sided PSD per Hz, P(f) = 2π Φ(2πf), folded
    // at the sampling rate (the samples alias the continuous spectrum:
    // Σ_m P(|f + m fs|)), compared in 12 log-spaced bands from 2 df to fs/4.
    const std::vector<double> est = welch(x[c], seg, fs);
    const auto analytic = [&](double f) {
      double s = 0.0;
      for (int m = -400; m <= 400; ++m) s += 2 * kPi * dryden_psd(p, c, 2 * kPi * std::abs(f + m * fs));
      return s;
    };
    const double f_lo = 2 * df, f_hi = fs / 4;
    const int bands = 12;
    for (int b = 0; b < bands; ++b) {
      const double a = f_lo * std::pow(f_hi / f_lo, static_cast<double>(b) / bands);
      const double z = f_lo * std::pow(f_hi / f_lo, static_cast<double>(b + 1) / bands);
      double se = 0, sa = 0;
      int bins = 0;
      for (std::size_t k = 1; k < est.size(); ++k) {
        const double f = k * df;
        if (f < a || f >= z) continue;
        se += est[k];
        sa += analytic(f);
        ++bins;
      }
      ASSERT_GT(bins, 0);
      EXPECT_NEAR(se / sa, 1.0, 0.2) << "component " << c << ", band " << a << "–" << z << " Hz (" << bins
                                     << " bins), L = " << length[c];
    }
  }
}

}  // namespace
}  // namespace qcd
