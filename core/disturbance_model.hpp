#pragma once
/// All disturbances of SPEC §3 as one object implementing simulate()'s
/// disturbance interface (core/simulate.hpp), templated on the scalar (double,
/// ceres::Jet). The random draws are doubles, deterministic given the seed.
///
/// The accelerations it returns, ordered by channel [φ, θ, ψ, z, x, y]:
///   d = A_ae sin(2t + φ_ae)·1 + s_en·d_ext(t; φ_ext) + r_k + d_wind(t, state)
/// with
///  - A_ae sin(2t), d_ext: the formulas of core/disturbances.hpp;
///  - r_k, the seed's `rand`: six independent draws, uniform on [0, A_sn), one
///    per channel (the seed calls rand once in each channel's equation), drawn
///    in channel order at begin_period() and held over that control period;
///  - d_wind, present when a wind source (gust or Dryden) is on: with the wind
///    velocity v_w(t) (gust + turbulence, world frame) and the vehicle velocity
///    v = (ẋ, ẏ, ż), the relative air velocity r = v_w − v gives
///      the drag force c_w·r:  d_x += c_w r_x/m,  d_y += c_w r_y/m,  d_z += c_w r_z/m;
///      the moment c_wm·(ẑ × r) expressed in the yaw frame, i.e. with
///      r_f = cψ r_x + sψ r_y (forward) and r_l = −sψ r_x + cψ r_y (left):
///        d_θ += c_wm r_f / Jyy,   d_φ += −c_wm r_l / Jxx.
///    This is the moment of the drag acting above the centre of mass (a lever
///    h along body z, c_wm = h·c_w): it tilts the thrust downwind (a wind
///    along +x raises θ, and θ > 0 pushes +x in SPEC §2), as the rotor-flapping
///    moment of a real rotor does. Without any wind source there is no air
///    drag at all (the seed's nominal runs have none);
///  - measurement noise is not a force: measure() adds N(0, σ_i²) to each
///    state the controller sees.
/// Independent random streams (derived from `seed`) feed the `rand` term, the
/// measurement noise and the Dryden filters, so switching one on or off does
/// not change the others' draws.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/disturbances.hpp"
#include "core/dryden.hpp"
#include "core/params.hpp"
#include "core/plant.hpp"
#include "core/random.hpp"

namespace qcd {

/// The 1−cos gust of SPEC §3 and the vehicle's air-drag coefficients.
struct GustOptions {
  bool enabled = false;
  double peak = 3.0;   ///< m/s, gust speed along `direction` once fully developed
  double start = 8.0;  ///< s
  double ramp = 1.0;   ///< s, rise time of the 1−cos shape
  Vec3<double> direction = Vec3<double>(1.0, 1.0, 0.0) / std::sqrt(2.0);  ///< normalised internally
  double drag = 0.3;    ///< c_w (N·s/m); used whenever a wind source is on
  double moment = 0.0;  ///< c_wm (N·m·s/m); used whenever a wind source is on
};

/// Dryden turbulence (core/dryden.hpp), added to the gust's wind.
struct DrydenOptions {
  bool enabled = false;
  double altitude = 10.0;   ///< m above ground (MIL-HDBK-1797 low altitude: up to 304.8 m)
  double wind_at_6m = 3.0;  ///< m/s, W20: the wind at 20 ft that sets the intensities
  double airspeed = 0.0;    ///< m/s, V through the frozen field; 0: the mean wind at `altitude`
  Vec3<double> direction = Vec3<double>(1.0, 1.0, 0.0) / std::sqrt(2.0);  ///< mean-wind heading: u along
                            ///< its horizontal part, v along ẑ × u, w along +z
  /// The MIL-HDBK-1797 parameters these options give.
  DrydenParameters parameters() const {
    return dryden_low_altitude(altitude, wind_at_6m, airspeed > 0.0 ? airspeed : mean_wind_at(altitude, wind_at_6m));
  }
};

struct DisturbanceOptions {
  double aero_amplitude = 1.0;    ///< A_ae (rad/s² or m/s²)
  double sensor_amplitude = 1.0;  ///< A_sn: uniform [0, A_sn) per channel, redrawn each control period
  double external_scale = 1.0;    ///< s_en (0 turns the external term off)
  /// Phases (rad) of the periodic terms: φ_ext of the external term's
  /// fundamental πt/6 (core/disturbances.hpp), φ_ae in A_ae sin(2t + φ_ae).
  /// 0 is the seed's disturbance.
  double external_phase = 0.0;
  double aero_phase = 0.0;
  GustOptions gust;
  DrydenOptions dryden;
  std::array<double, 12> measurement_sigma{};  ///< σ per state of the Gaussian noise the controller sees
  std::uint64_t seed = 1;

  /// True when every amplitude is finite and nonnegative, the gust ramp is
  /// positive, directions are nonzero, the Dryden altitude is in (0, 304.8] m;
  /// otherwise false with every problem (named by option) in *error.
  bool is_valid(std::string* error) const;
};

/// Stream indices of SeededRandom for each noise source.
enum DisturbanceStream : std::uint64_t { kStreamSensor = 1, kStreamMeasurement = 2, kStreamDryden = 3 };

template <class T>
class DisturbanceModel {
 public:
  /// `params` gives m, Jxx and Jyy (force and moment → acceleration); P is
  /// double or T. Throws std::invalid_argument when the options are invalid.
  template <class P>
  DisturbanceModel(const DisturbanceOptions& options, const QuadParamsTpl<P>& params)
      : options_(options),
        m_(T(params.m)),
        Jxx_(T(params.Jxx)),
        Jyy_(T(params.Jyy)),
        sensor_random_(options.seed, kStreamSensor),
        measurement_random_(options.seed, kStreamMeasurement) {
    std::string error;
    if (!options.is_valid(&error)) throw std::invalid_argument(error);
    gust_direction_ = options.gust.direction.normalized();
    wind_active_ = options.gust.enabled || options.dryden.enabled;
    if (options.dryden.enabled) {
      Vec3<double> u = options.dryden.direction;
      u.z() = 0.0;
      u.normalize();
      dryden_frame_.col(0) = u;
      dryden_frame_.col(1) = Vec3<double>(-u.y(), u.x(), 0.0);
      dryden_frame_.col(2) = Vec3<double>::UnitZ();
      dryden_.emplace(options.dryden.parameters(), options.seed, kStreamDryden);
    }
  }

  /// Accelerations [φ, θ, ψ, z, x, y] at stage time t (s); the wind terms
  /// use the state's velocities and yaw.
  Vec6<T> operator()(double t, const PlantVec<T>& state) const {
    using std::cos;
    using std::sin;
    const Vec6<double> known = deterministic_terms(t) + sensor_;
    Vec6<T> d = known.cast<T>();
    if (wind_active_) {
      const Vec3<double> wind = wind_velocity(t);
      const T rx = T(wind.x()) - state(kXDot);
      const T ry = T(wind.y()) - state(kYDot);
      const T rz = T(wind.z()) - state(kZDot);
      const T cw = T(options_.gust.drag);
      d(kChX) += cw * rx / m_;
      d(kChY) += cw * ry / m_;
      d(kChZ) += cw * rz / m_;
      if (options_.gust.moment != 0.0) {
        const T cwm = T(options_.gust.moment);
        const T c = cos(state(kPsi)), s = sin(state(kPsi));
        const T forward = c * rx + s * ry;
        const T left = -s * rx + c * ry;
        d(kChTheta) += cwm * forward / Jyy_;
        d(kChPhi) -= cwm * left / Jxx_;
      }
    }
    return d;
  }

  /// Draws the per-period random terms for the period starting at t: the
  /// `rand` term, and the Dryden field advanced to t (times must not
  /// decrease; an earlier or equal t does not advance it).
  void begin_period(double t) {
    if (options_.sensor_amplitude > 0.0)
      for (int c = 0; c < kChannelCount; ++c) sensor_(c) = options_.sensor_amplitude * sensor_random_.uniform();
    if (dryden_) {
      if (t > last_period_) dryden_->advance(t - last_period_);
      last_period_ = std::max(last_period_, t);
    }
  }

  /// x plus the measurement noise (one draw per state with σ > 0, in state
  /// order, per call: call once per control period).
  Vec12<T> measure(const Vec12<T>& x) {
    Vec12<T> y = x;
    for (int i = 0; i < kStateSize; ++i) {
      const double sigma = options_.measurement_sigma[static_cast<std::size_t>(i)];
      if (sigma > 0.0) y(i) += T(sigma * measurement_random_.normal());
    }
    return y;
  }

  /// Wind velocity (m/s, world frame) at t: the gust at t plus the turbulence
  /// held for the current control period.
  Vec3<double> wind_velocity(double t) const {
    Vec3<double> w = Vec3<double>::Zero();
    if (options_.gust.enabled)
      w += gust_speed(t, options_.gust.peak, options_.gust.start, options_.gust.ramp) * gust_direction_;
    if (dryden_) w += dryden_frame_ * dryden_->velocity();
    return w;
  }

  /// A_ae sin(2t) + s_en d_ext(t) (SPEC §3): the terms that depend on t alone.
  /// Remembers the last two times (RK4 asks for t_k + h/2 twice and the end
  /// of one period is the start of the next), so a model must not be shared
  /// between threads; each run owns its own.
  const Vec6<double>& deterministic_terms(double t) const {
    for (int i = 0; i < 2; ++i)
      if (cache_t_[i] == t) return cache_d_[i];
    const int slot = cache_next_;
    cache_next_ = 1 - cache_next_;
    cache_t_[slot] = t;
    // The three cosines of external_disturbance() (core/disturbances.hpp) are
    // harmonics of θ = πt/6: cos 3θ = 4c³ − 3c, cos 4θ = 2(2c² − 1)² − 1 with
    // c = cos θ, so one cosine serves all three (each within a few 1e-16 of the
    // direct evaluation; the test checks them against SPEC §3 to 1e-14).
    const double c1 = std::cos(std::numbers::pi / 6.0 * t + options_.external_phase);
    const double c2 = 2.0 * c1 * c1 - 1.0;
    const double c3 = (4.0 * c1 * c1 - 3.0) * c1;  // cos(πt/2)
    const double c4 = 2.0 * c2 * c2 - 1.0;         // cos(2πt/3)
    const double s = options_.external_scale;
    const double rot = s * (7.0 + 2.0 * c4), yaw = s * (5.0 + 2.0 * c3), trans = s * (18.0 + 4.0 * c1);
    Vec6<double>& d = cache_d_[slot];
    d << rot, rot, yaw, -trans, trans, trans;
    if (options_.aero_amplitude != 0.0) d.array() += options_.aero_amplitude * std::sin(2.0 * t + options_.aero_phase);
    return d;
  }

  /// The `rand` term r_k held over the current period.
  const Vec6<double>& sensor_term() const { return sensor_; }
  /// Turbulence (u, v, w) of the current period, in the mean-wind frame; zero without Dryden.
  Vec3<double> turbulence() const { return dryden_ ? Vec3<double>(dryden_->velocity()) : Vec3<double>::Zero(); }
  const DisturbanceOptions& options() const { return options_; }

 private:
  DisturbanceOptions options_;
  T m_, Jxx_, Jyy_;
  SeededRandom sensor_random_, measurement_random_;
  Vec6<double> sensor_ = Vec6<double>::Zero();
  Vec3<double> gust_direction_ = Vec3<double>::Zero();
  bool wind_active_ = false;
  std::optional<DrydenTurbulence> dryden_;
  Mat3<double> dryden_frame_ = Mat3<double>::Identity();
  double last_period_ = 0.0;
  mutable std::array<double, 2> cache_t_{std::nan(""), std::nan("")};
  mutable std::array<Vec6<double>, 2> cache_d_{Vec6<double>::Zero(), Vec6<double>::Zero()};
  mutable int cache_next_ = 0;
};

}  // namespace qcd
