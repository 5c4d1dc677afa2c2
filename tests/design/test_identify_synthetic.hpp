#pragma once
// Synthetic flight logs for the identification tests: the 13-state rigid-body
// model of core/ (rigid_body_derivative + the actuator lag) flown by a simple
// body-rate controller, sampled at irregular instants with gaps, motor
// cut-offs and Gaussian noise of known σ.
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/integrate.hpp"
#include "core/params.hpp"
#include "core/rigid_body_model.hpp"
#include "design/identify.hpp"

namespace qcd::test {

struct SyntheticOptions {
  unsigned seed = 1;
  double duration = 3.0;         ///< s
  double dt = 1e-3;              ///< nominal step (s)
  double jitter = 0.2;           ///< steps uniform in dt·[1 − jitter, 1 + jitter]
  double sigma_gyro = 0.0;       ///< rad/s
  double sigma_acc = 0.0;        ///< m/s²
  double roll_pitch_rate = 4.0;  ///< amplitude of the random rate references (rad/s)
  double yaw_rate = 3.0;
  double ref_period = 0.12;      ///< s between reference changes
  int substeps = 1;              ///< RK4 steps per log interval
  /// The body-rate controller's gain (1/s): torque = J·rate_gain·(reference − ω).
  /// A feedback gain makes the commands depend on the torque disturbances
  /// (closed-loop data); a low one leaves them mostly exogenous.
  double rate_gain = 40.0;
  std::vector<double> gaps = {0.9};           ///< times of 6-step gaps
  std::vector<double> cutoffs = {1.7};        ///< times of 40 ms all-motors-off periods
  Vec3<double> torque_bias = Vec3<double>::Zero();  ///< constant body torque on the vehicle (N·m)
  double delay = 0.0;            ///< the rotors get the command logged `delay` seconds earlier
  /// true: over each log step the rotors get the mean of the delayed held
  /// command (design::delayed_command, the identification model's input);
  /// false: the delayed held command itself, switching inside the step
  /// (resolved to the RK4 substep: use many substeps).
  bool delay_as_step_mean = false;
  /// Unmeasured torque disturbance (process noise): a Gauss–Markov process
  /// per axis of stationary σ torque_noise (N·m) and correlation time
  /// torque_noise_time (s), held over each log step.
  double torque_noise = 0.0;
  double torque_noise_time = 0.02;
  /// Coloured measurement noise: AR(1) per signal, e_k = ρ e_{k−1} + √(1−ρ²) σ ξ_k.
  double noise_rho = 0.0;
  /// Seed of the noise and disturbance stream (0: seed + 7919).
  unsigned noise_seed = 0;
};

/// The true vehicle of the synthetic tests (Crazyflie-like, c0 ≠ 0).
inline QuadParams synthetic_truth() {
  QuadParams p = crazyflie2_params();
  p.actuator.motor_lag = 0.035;
  p.actuator.c0 = 2.0e-3;
  p.actuator.c1 = 0.07;
  p.actuator.c2 = 0.095;
  p.layout.yaw_per_thrust = 0.0062;
  p.Jxx = 1.42e-5;
  p.Jyy = 1.51e-5;
  p.Jzz = 2.25e-5;
  return p;
}

inline design::FlightLog synthetic_log(const QuadParams& p, const SyntheticOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::mt19937_64 noise_rng(o.noise_seed ? o.noise_seed : o.seed + 7919);
  Vec3<double> disturbance = Vec3<double>::Zero();
  Vec4<double> colour = Vec4<double>::Zero();
  bool first_sample = true;
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  design::FlightLog log;
  RigidVec<double> s = RigidVec<double>::Zero();
  s(kRbQuat) = 1.0;
  const double hover = 0.5 * (std::sqrt(p.actuator.c1 * p.actuator.c1 - 4 * p.actuator.c2 * (p.actuator.c0 - p.m * p.g / 4)) -
                              p.actuator.c1) / p.actuator.c2;
  Vec4<double> a = Vec4<double>::Constant(hover);  // actuator states
  Vec3<double> ref = Vec3<double>::Zero();
  double next_ref = 0.0, thrust_scale = 1.0;
  const Vec3<double> j(p.Jxx, p.Jyy, p.Jzz);
  double t = 0.0;
  std::size_t gap_i = 0;
  design::FlightLog history;  // the commands so far, for the delayed plant input
  while (t < o.duration) {
    if (t >= next_ref) {
      ref = Vec3<double>(o.roll_pitch_rate * uni(rng), o.roll_pitch_rate * uni(rng), o.yaw_rate * uni(rng));
      thrust_scale = 1.0 + 0.35 * uni(rng);
      next_ref += o.ref_period;
    }
    const Vec3<double> omega = s.segment<3>(kRbRate);
    const Vec3<double> torque = j.cwiseProduct(o.rate_gain * (ref - omega));
    const Vec4<double> wrench(thrust_scale * p.m * p.g, torque(0), torque(1), torque(2));
    Vec4<double> u = actuator_command(p.layout, p.actuator, wrench).state;
    for (double c : o.cutoffs)
      if (t >= c && t < c + 0.04) u.setZero();
    // Record the sample at t (before the step), as a logger would.
    const RotorOutput<double> rot = rotor_output(p, a, a);  // `command`: the thrust follows the lagged state
    const Vec3<double> sf = specific_force(p, s, rot, Vec3<double>(Vec3<double>::Zero()));
    log.t.push_back(t);
    if (o.noise_rho > 0.0) {
      const double rho = first_sample ? 0.0 : o.noise_rho, w = std::sqrt(1.0 - rho * rho);
      for (int i = 0; i < 3; ++i) colour(i) = rho * colour(i) + w * o.sigma_gyro * gauss(noise_rng);
      colour(3) = rho * colour(3) + w * o.sigma_acc * gauss(noise_rng);
      log.gyro.push_back(omega + colour.head<3>());
      log.specific_force_z.push_back(sf(2) + colour(3));
    } else {
      log.gyro.push_back(omega + o.sigma_gyro * Vec3<double>(gauss(rng), gauss(rng), gauss(rng)));
      log.specific_force_z.push_back(sf(2) + o.sigma_acc * gauss(rng));
    }
    first_sample = false;
    log.command.push_back(u);
    // Step to the next sample with the command held.
    double h = o.dt * (1.0 + o.jitter * uni(rng));
    if (gap_i < o.gaps.size() && t >= o.gaps[gap_i]) { h = 6.0 * o.dt; ++gap_i; }
    // The plant input over the step: the command logged `delay` earlier.
    auto input_at = [&](double tau) -> Vec4<double> {
      if (o.delay <= 0.0) return u;
      std::size_t j = log.t.size() - 1;
      while (j > 0 && log.t[j] > tau - o.delay) --j;
      return log.command[j];
    };
    Vec4<double> u_mean = u;
    if (o.delay > 0.0 && o.delay_as_step_mean) {
      history.t = log.t;
      history.t.push_back(t + h);
      history.command = log.command;
      history.command.push_back(u);
      u_mean = design::delayed_command(history, log.t.size() - 1, o.delay);
    }
    if (o.torque_noise > 0.0) {
      const double e = std::exp(-h / o.torque_noise_time), w = o.torque_noise * std::sqrt(1.0 - e * e);
      for (int i = 0; i < 3; ++i) disturbance(i) = e * disturbance(i) + w * gauss(noise_rng);
    }
    const Vec3<double> body_torque = o.torque_bias + disturbance;
    using Full = Eigen::Matrix<double, 17, 1>;
    Full x;
    x << s, a;
    Vec4<double> u_plant = u;
    const auto f = [&](double, const Full& y) {
      RigidVec<double> ys = y.head<13>();
      const Vec4<double> ya = y.tail<4>();
      Full d;
      d.head<13>() = rigid_body_derivative(p, ys, rotor_output(p, ya, ya), Vec3<double>(Vec3<double>::Zero()), body_torque);
      d.tail<4>() = actuator_rate(p.actuator, ya, u_plant);
      return d;
    };
    for (int i = 0; i < o.substeps; ++i) {
      const double ts = t + i * h / o.substeps;
      u_plant = o.delay_as_step_mean ? u_mean : input_at(ts + 0.5 * h / o.substeps);
      x = rk4_step(f, ts, x, h / o.substeps);
    }
    s = x.head<13>();
    s.segment<4>(kRbQuat).normalize();
    a = x.tail<4>();
    t += h;
  }
  return log;
}

/// The identification options of the synthetic tests: the eight parameters
/// free, started 25 % away from the truth.
inline design::IdentificationOptions synthetic_options(const QuadParams& truth) {
  design::IdentificationOptions o;
  o.vehicle = truth;
  const design::IdentParam ids[] = {design::IdentParam::T_m, design::IdentParam::c0,    design::IdentParam::c1,
                                    design::IdentParam::c2,  design::IdentParam::K_tau, design::IdentParam::Jxx,
                                    design::IdentParam::Jyy, design::IdentParam::Jzz};
  double factor = 1.25;
  for (auto id : ids) {
    design::FreeParameter f;
    f.id = id;
    f.initial = design::get_param(truth, id) * factor;
    factor = factor > 1.0 ? 0.8 : 1.25;
    f.lower = id == design::IdentParam::c0 ? -0.05 : (id == design::IdentParam::T_m ? 1e-3 : 0.0);
    o.free.push_back(f);
  }
  o.num_threads = 2;
  return o;
}

/// A synthetic log as a CSV in the Crazyflie column layout (PWM = u·65536).
inline std::string synthetic_csv(const design::FlightLog& log) {
  std::ostringstream s;
  s.precision(17);
  s << "time_s,acc_z_mps2,gyro_x_radps,gyro_y_radps,gyro_z_radps,motor_m1_pwm,motor_m2_pwm,motor_m3_pwm,motor_m4_pwm\n";
  for (std::size_t k = 0; k < log.size(); ++k) {
    s << log.t[k] + 10.0 << "," << log.specific_force_z[k] << "," << log.gyro[k](0) << "," << log.gyro[k](1) << ","
      << log.gyro[k](2);
    for (int i = 0; i < 4; ++i) s << "," << log.command[k](i) * 65536.0;
    s << "\n";
  }
  return s.str();
}

}  // namespace qcd::test
