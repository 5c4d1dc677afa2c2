#pragma once
/// Parameter identification from flight logs (issue 6): equation-error
/// initial guess, then output error by multiple shooting with Ceres on a
/// SuiteSparse-backed sparse linear solver, covariance and identifiability.
///
/// The model is the rotational part of SPEC §2's rigid-body model
/// (J ω̇ = τ − ω × Jω + Jr·ω × (0, 0, Ω̄)) with the `command` actuator
/// (SPEC §2's motor lag T_m on the thrust, f = c0 + c1·ω + c2·ω², Ω̄ from the
/// lagged commands; the speed lag of ideal rotors does not apply); the measured signals are the
/// three body rates (gyro) and the body-z specific force (accelerometer z).
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/param_registry.hpp"
#include "core/params.hpp"
#include "core/scalar.hpp"
#include "core/status.hpp"
#include "core/state.hpp"

namespace qcd::design {

/// One flight log in SI units, one entry per logged sample.
struct FlightLog {
  std::vector<double> t;                 ///< s, strictly increasing (need not be uniform)
  std::vector<Vec3<double>> gyro;        ///< body rates p, q, r (rad/s)
  std::vector<double> specific_force_z;  ///< accelerometer z, body frame (m/s²)
  std::vector<Vec4<double>> command;     ///< normalised motor commands u_i ∈ [0, 1], held to the next sample

  std::size_t size() const { return t.size(); }
  /// Checks sizes, finiteness and strictly increasing time; names the first bad sample.
  bool is_valid(std::string* error) const;
};

/// The parameters `identify` can free (names as in case files and identification.json).
/// tau_bx, tau_by, tau_bz (N·m) and delay (s) are terms of the identification
/// model beyond the vehicle (ModelTerms): a constant body torque (a centre of
/// mass off the rotor centre, mismatched motors or propellers) and a transport
/// delay of the logged commands before they reach the motor lag.
/// The unknowns of an identification are registry parameters
/// (core/param_registry.hpp): its names, units and homes; of them only
/// T_m, c0, c1, c2, K_tau, Jxx, Jyy, Jzz, Jr, m (the vehicle's) and tau_bx,
/// tau_by, tau_bz, delay (the model terms) can be estimated.
using IdentParam = Param;
inline constexpr int kMaxIdentifiedParameters = 14;

/// Parses the names of the estimable parameters; false otherwise.
bool parse_param(std::string_view text, IdentParam* out);
/// The comma-separated list of accepted names (for error messages).
std::string param_names_list();

/// The terms of the identification model that are not vehicle parameters.
/// Zero (the default) is the plain SPEC §2 model the simulator flies.
template <class T>
struct ModelTermsTpl {
  Vec3<T> torque_bias = Vec3<T>::Zero();  ///< constant body torque added to the rotors' (N·m)
  T delay = T(0);                         ///< the command reaching the lag at t is the one logged at t − delay (s)
  /// Every rotor's thrust is the curve's times this (a flight's battery
  /// state: the hover command differs between logs; per log, one log at 1).
  T thrust_scale = T(1);
  template <class U>
  ModelTermsTpl<U> cast() const {
    ModelTermsTpl<U> m;
    m.torque_bias = torque_bias.template cast<U>();
    m.delay = U(delay);
    m.thrust_scale = U(thrust_scale);
    return m;
  }
};
using ModelTerms = ModelTermsTpl<double>;

/// True for the parameters that live in ModelTerms rather than in the vehicle.
inline bool is_model_term(IdentParam id) { return param_info(id).home == ParamHome::model_term; }

/// The value of one parameter in a vehicle and model terms.
template <class T>
T get_param(const QuadParamsTpl<T>& p, const ModelTermsTpl<T>& m, IdentParam id) {
  switch (id) {
    case IdentParam::tau_bx: return m.torque_bias(0);
    case IdentParam::tau_by: return m.torque_bias(1);
    case IdentParam::tau_bz: return m.torque_bias(2);
    case IdentParam::delay: return m.delay;
    case IdentParam::thrust_scale: return m.thrust_scale;
    default: return vehicle_value(p, id);
  }
}
/// The same for a vehicle alone (the model terms at zero).
template <class T>
T get_param(const QuadParamsTpl<T>& p, IdentParam id) {
  return get_param(p, ModelTermsTpl<T>(), id);
}
template <class T>
void set_param(QuadParamsTpl<T>* p, ModelTermsTpl<T>* m, IdentParam id, const T& v) {
  switch (id) {
    case IdentParam::tau_bx: m->torque_bias(0) = v; break;
    case IdentParam::tau_by: m->torque_bias(1) = v; break;
    case IdentParam::tau_bz: m->torque_bias(2) = v; break;
    case IdentParam::delay: m->delay = v; break;
    case IdentParam::thrust_scale: m->thrust_scale = v; break;
    default: set_vehicle_value(p, id, v); break;
  }
}

/// A parameter to estimate, with optional bounds and Gaussian prior.
struct FreeParameter {
  IdentParam id = IdentParam::T_m;
  double initial = std::numeric_limits<double>::quiet_NaN();  ///< NaN: the vehicle's value
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double prior_mean = std::numeric_limits<double>::quiet_NaN();
  double prior_std = 0.0;  ///< > 0: adds the residual (value − prior_mean)/prior_std
  /// −1: one value shared by every log. k ≥ 0: a nuisance term of log k of a
  /// joint identification only (model terms only: torque bias, delay), each
  /// log its own value; named "tau_bx[log10]".
  int log = -1;
};

enum class RobustLoss { none, huber, cauchy };
enum class LinearSolver { sparse_schur, sparse_normal_cholesky };
std::string_view to_string(LinearSolver s);

struct IdentificationOptions {
  QuadParams vehicle;                 ///< structure and the values of the fixed parameters
  ModelTerms terms;                   ///< values of the fixed model terms (torque bias, delay)
  std::vector<FreeParameter> free;    ///< at most kMaxIdentifiedParameters, each at most once
  std::vector<std::pair<double, double>> windows;  ///< [t0, t1] (s) of the log to use; empty: all
  double segment_length = 0.2;        ///< s; shooting segments are cut to about this length
  double gap_factor = 3.0;            ///< a step > gap_factor × median step cuts the segment
  int min_segment_samples = 8;        ///< shorter pieces are dropped
  RobustLoss loss = RobustLoss::huber;
  double loss_scale = 3.0;            ///< in units of the whitened residual (noise σ)
  bool equation_error_guess = true;   ///< start from the equation-error estimate
  LinearSolver linear_solver = LinearSolver::sparse_schur;
  int max_iterations = 100;
  bool nonmonotonic_steps = false;    ///< Ceres use_nonmonotonic_steps (accept steps that raise the cost a little)
  double function_tolerance = 1e-9;   ///< Ceres: relative cost change
  double parameter_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  int num_threads = 2;
  /// Smallest eigenvalue of the normalised (unit-diagonal) information matrix
  /// of the free parameters below which a direction counts as not separable.
  double rank_tolerance = 1e-8;
  /// A parameter whose conditional relative standard error (all others known)
  /// exceeds this (its standard error is larger than its value; for one whose
  /// bounds admit zero, larger than the larger of its value and its scale) is
  /// reported as not informed by the data, and a direction along which one
  /// standard error moves some parameter by more than this is not separable.
  double max_relative_std = 1.0;
  /// Whitening levels re-estimated from the fit: after a first solve, each
  /// signal's σ becomes the robust spread (1.4826·MAD) of its residuals and
  /// the problem is solved again. For logs whose model error exceeds the
  /// sensor noise (filtered gyros): the second-difference estimate then
  /// measures only the sensor noise, weights the signals by it and puts every
  /// residual into the linear part of the robust loss.
  bool noise_from_residuals = false;
  int first_stage_iterations = 15;    ///< iteration limit of the first solve when noise_from_residuals
  /// Fixed noise levels (gyro x, y, z in rad/s, specific force in m/s²); NaN: estimated from the data.
  Vec4<double> noise_sigma = Vec4<double>::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Segment block bootstrap of the estimates (0: off): replicates drawn by
  /// resampling blocks of consecutive shooting segments (about
  /// bootstrap_block seconds, within one window) with replacement, each
  /// replicate one Gauss–Newton step from the solution on the reweighted
  /// segments (their reduced information and gradient at the solution).
  int bootstrap_replicates = 0;
  double bootstrap_block = 1.0;  ///< s
  unsigned long bootstrap_seed = 1;
  bool bootstrap_leverage_correction = true;  ///< each block's gradient as at the fit without it (see identify.cpp)
  /// A log whose unexplained-to-rotor torque spread ratio on an axis
  /// exceeds this excites that axis weakly (ExcitationStats); an inertia or
  /// K_τ that takes half or more of its information from such logs is warned of.
  double weak_excitation_ratio = 0.5;
  bool progress = false;                         ///< one line per iteration on stderr
  const std::atomic<bool>* interrupt = nullptr;  ///< when it becomes true the solver stops, keeping the best iterate

  bool is_valid(std::string* error) const;
};

/// A shooting segment: samples [begin, end) of the log, all steps below the gap limit.
struct Segment {
  std::size_t begin = 0, end = 0;
  int window = 0;
};

/// One flight of a joint identification: its samples, the windows to fit
/// (its own time base; empty: all of it) and a name for its nuisance terms.
struct LogInput {
  std::string name;
  FlightLog log;
  std::vector<std::pair<double, double>> windows;
};

/// Several logs as one: log k's samples follow log k−1's after a gap of
/// `kJoinGap` seconds (so no shooting segment, lag or delay spans two
/// flights), its times shifted by offset[k]; the windows in the joined time
/// base, each with its log. One log is joined to itself (offset 0).
struct JoinedLogs {
  FlightLog log;
  std::vector<double> offset;                      ///< per log: joined time = log time + offset
  std::vector<std::pair<double, double>> windows;  ///< joined time base
  std::vector<int> log_of_window;
  std::vector<std::size_t> first_sample;           ///< per log, its first sample in `log`
};
inline constexpr double kJoinGap = 10.0;
JoinedLogs join_logs(const std::vector<LogInput>& logs);

struct ParameterEstimate {
  IdentParam id = IdentParam::T_m;
  std::string name;
  double initial = 0.0;          ///< the case's (or vehicle's) start value
  double equation_error = 0.0;   ///< the equation-error estimate (= initial when not estimated that way)
  double value = 0.0;            ///< output-error estimate
  double std = std::numeric_limits<double>::quiet_NaN();  ///< standard error, NaN when not identifiable
  double ci_low = std::numeric_limits<double>::quiet_NaN(), ci_high = std::numeric_limits<double>::quiet_NaN();
  /// Segment block bootstrap (IdentificationOptions::bootstrap_replicates):
  /// standard deviation and 2.5/97.5 percentiles of the replicates.
  double boot_std = std::numeric_limits<double>::quiet_NaN();
  double boot_low = std::numeric_limits<double>::quiet_NaN(), boot_high = std::numeric_limits<double>::quiet_NaN();
  bool identifiable = true;
  bool at_bound = false;
  /// Held at its start value: found at the start not informed, or not the
  /// first of a set the data cannot separate (see IdentificationSummary::unidentifiable).
  bool held = false;
};

/// A set of parameters the data cannot separate, and (for two) the combination it does determine.
struct Unidentifiable {
  std::vector<std::string> names;
  std::vector<double> null_direction;  ///< d log p_i along which the fit does not change (unit norm)
  std::string reason;                  ///< human-readable explanation
  std::string combination;             ///< e.g. "K_tau/Jzz"; empty when none is reported
  double value = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();
};

/// Residual statistics of one measured signal.
struct SignalStats {
  std::string name;   ///< gyro_x, gyro_y, gyro_z, specific_force_z
  std::string unit;
  double sigma = 0.0; ///< noise level used for whitening (estimated or given)
  double rms = 0.0;   ///< RMS of predicted − measured (physical units), final parameters
  double rms_initial = 0.0;  ///< the same at the output-error start
  double mean = 0.0;  ///< mean residual
  long samples = 0;
};

/// How strongly one log excites the rotational dynamics beyond what
/// unmeasured torques do (per body axis x, y, z), from the fitted model: the
/// torque the rotors apply (commanded, lagged) and the torque the model does
/// not explain, J ω̇ + ω × Jω − Jr ω × Ω̄ − τ with ω̇ by local regression over
/// ±20 samples; spreads are 1.4826·MAD about the median. Under closed-loop
/// hover the on-board controller's torque mostly opposes unmeasured torques:
/// the ratio is near 1 and the commanded torque anti-correlates with the
/// unexplained one, which biases the inertias (and K_τ) the data give.
struct ExcitationStats {
  std::string log;
  Vec3<double> rate_rms = Vec3<double>::Zero();        ///< RMS body rate (rad/s)
  Vec3<double> torque_spread = Vec3<double>::Zero();   ///< spread of the rotor torque (N·m)
  Vec3<double> unexplained_spread = Vec3<double>::Zero();  ///< spread of the unexplained torque (N·m)
  Vec3<double> ratio = Vec3<double>::Zero();           ///< unexplained / rotor torque spread
  Vec3<double> correlation = Vec3<double>::Zero();     ///< of rotor and unexplained torque (Pearson)
  long samples = 0;
};

struct IdentificationSummary {
  bool ok = false;          ///< the solver ran (false: no usable data; see message)
  bool converged = false;   ///< Ceres reported CONVERGENCE
  bool partial = false;     ///< stopped by the interrupt flag: the best iterate so far
  std::string message;      ///< Ceres' termination message or why nothing ran
  std::string termination;  ///< CONVERGENCE, NO_CONVERGENCE, USER_SUCCESS, FAILURE
  std::string linear_solver;  ///< the one that ran, with its library ("SPARSE_SCHUR (SUITE_SPARSE)")
  int iterations = 0;
  double seconds = 0.0;            ///< wall time of identify()
  double solver_seconds = 0.0;     ///< of which Ceres' Solve
  double jacobian_seconds = 0.0;   ///< of which residual + Jacobian evaluation
  double linear_solver_seconds = 0.0;
  double covariance_seconds = 0.0; ///< identifiability analysis + ceres::Covariance
  double initial_cost = 0.0, final_cost = 0.0;
  long residuals = 0;       ///< number of scalar residuals
  long dof = 0;             ///< residuals − estimated unknowns (segment states included)
  double residual_variance = 1.0;  ///< s² = Σ r̃² / dof of the whitened, robustified residuals
  double rms_residual = 0.0;       ///< RMS of the whitened residuals
  bool covariance_ok = false;
  std::string covariance_message;
  int bootstrap_replicates = 0;       ///< replicates used (0: no bootstrap)
  int bootstrap_block_segments = 0;   ///< segments per block
  int bootstrap_blocks = 0;           ///< blocks resampled per replicate
  double bootstrap_seconds = 0.0;
  std::string bootstrap_message;      ///< what the bootstrap intervals are
  std::vector<ParameterEstimate> parameters;
  std::vector<Unidentifiable> unidentifiable;
  std::vector<SignalStats> signals;
  std::vector<ExcitationStats> excitation;  ///< per log
  /// [parameter][window]: the share of the parameter's information (the
  /// diagonal of the reduced information) each fitted window contributes.
  std::vector<std::vector<double>> information_share;
  /// Warnings a reader must see (e.g. an inertia informed only by weakly
  /// excited closed-loop data), one sentence each.
  std::vector<std::string> warnings;
  std::vector<Segment> segments;  ///< in the joined log (JoinedLogs) of the logs fitted
  double median_step = 0.0;
  QuadParams fitted;        ///< the vehicle with the estimates in place
  ModelTerms fitted_terms;  ///< the model terms with the estimates in place (log 0's for per-log terms)
  std::vector<ModelTerms> fitted_terms_of_log;     ///< per log: shared and its own terms in place
  std::vector<std::string> log_names;              ///< per log (LogInput::name)
  std::vector<std::pair<double, double>> windows;  ///< fitted windows, each in its log's time base
  std::vector<int> log_of_window;
  std::string noise_method; ///< how the whitening levels were obtained
  int first_stage_iterations = 0;  ///< iterations of the first solve (noise_from_residuals), included in `iterations`

  // Per used sample, for plots (final parameters).
  std::vector<double> t;  ///< its log's time base
  std::vector<int> window_of_sample;
  std::vector<Vec4<double>> measured, predicted;  ///< gyro x, y, z, specific force z

  /// One paragraph: status, solver, iterations, cost, parameters.
  std::string brief_report() const;
  /// The common status (core/status.hpp); `converged` and the estimates say how it ended.
  Termination status() const {
    return message.rfind("invalid", 0) == 0 ? Termination::invalid_options
           : partial                        ? Termination::interrupted
                                            : Termination::completed;
  }
};

/// Runs the identification. Never throws on data it cannot use: it returns
/// ok = false with the reason (check the log and the options first with
/// their is_valid).
IdentificationSummary identify(const FlightLog& log, const IdentificationOptions& options);
/// Joint identification over several flights of one vehicle: the vehicle
/// parameters shared, each log's nuisance terms (FreeParameter::log) its
/// own, options.windows ignored (each log has its windows). Every log must
/// contribute at least one segment (ok = false naming the log otherwise).
IdentificationSummary identify(const std::vector<LogInput>& logs, const IdentificationOptions& options);

/// A parameter set whose open-loop predictions are compared on held-out data.
struct PredictionSet {
  std::string name;  ///< "fitted", "crazyflie2", …
  QuadParams vehicle;
  ModelTerms terms;
};

/// Open-loop prediction error on data not fitted: the data are cut into
/// horizons of about `horizon` seconds (SPEC-free choice: cut as the shooting
/// segments are, gaps and motor cut-offs respected); each horizon starts from
/// the measured body rates and the set's own lagged commands, and is
/// integrated open loop over the logged commands (not within `warmup` of
/// where the lagged commands restart: the actuator state is unknown there). "hold" predicts the rates
/// and specific force of each horizon's first sample unchanged.
struct PredictionError {
  std::string name;  ///< the set's, or "hold"
  Vec4<double> rms = Vec4<double>::Zero();  ///< gyro x, y, z (rad/s), specific force z (m/s²)
};
struct ValidationResult {
  std::string name;  ///< the data's
  double horizon = 0.05;
  double warmup = 0.1;  ///< s after a lag restart (log start, gap, motors off) before a horizon may start
  long horizons = 0, samples = 0;  ///< samples compared (each horizon's first one excluded)
  std::vector<PredictionError> errors;  ///< "hold" first, then the sets in order
  // Per compared sample, for a figure: time, measured, and each set's prediction.
  std::vector<double> t;
  std::vector<Vec4<double>> measured;
  std::vector<std::vector<Vec4<double>>> predicted;  ///< [set][sample]
  /// One line: the RMS of each set.
  std::string brief() const;
};
ValidationResult validate_prediction(const FlightLog& log, const std::vector<std::pair<double, double>>& windows,
                                     double horizon, const std::vector<PredictionSet>& sets, double gap_factor = 3.0);

// ---- building blocks (exposed for tests) ----

/// Median of the time steps of the log (s).
double median_step(const FlightLog& log);
/// The shooting segments of SPEC-like multiple shooting: windows ∩ motors on,
/// cut at steps > gap_factor × median step and into pieces of ~segment_length.
std::vector<Segment> cut_segments(const FlightLog& log, const IdentificationOptions& options);
/// Noise level of a densely sampled smooth signal from the robust spread of
/// its second differences: σ = 1.4826·MAD(Δ²x)/√6 (values given per segment).
double estimate_noise_sigma(const std::vector<std::vector<double>>& pieces);
/// The equation-error estimate: thrust polynomial (and T_m by a 1-D search)
/// from m·a_z = Σ f_i, then inertias/K_τ from J ω̇ + ω × Jω − Jr ω × Ω̄ = τ
/// with ω̇ a local-regression derivative of the gyro (with the constant
/// torque bias and the command delay when they are free: the delay by a
/// 1-D search on the torque fit). Returns the vehicle and model terms with
/// the free parameters replaced (clamped into their bounds).
QuadParams equation_error_estimate(const FlightLog& log, const std::vector<Segment>& segments,
                                   const IdentificationOptions& options, ModelTerms* terms = nullptr);

/// The command held over [t_k, t_{k+1}) after the transport delay d ≥ 0:
/// the mean of the logged zero-order-hold command over [t_k − d, t_{k+1} − d]
/// (exactly command[k] for d = 0; continuous and piecewise linear in d).
template <class T>
Vec4<T> delayed_command(const FlightLog& log, std::size_t k, const T& d) {
  if (!(value_of(d) > 0.0) || k + 1 >= log.size()) return log.command[k].template cast<T>();
  const T s0 = T(log.t[k]) - d, s1 = T(log.t[k + 1]) - d;
  std::size_t j = k;
  while (j > 0 && log.t[j] > value_of(s0)) --j;  // last sample at or before s0 (or the first one)
  Vec4<T> acc = Vec4<T>::Zero();
  T pos = s0;
  for (;;) {
    const bool last = j + 1 >= log.size() || value_of(s1) <= log.t[j + 1];
    const T end = last ? s1 : T(log.t[j + 1]);
    acc += log.command[j].template cast<T>() * (end - pos);
    if (last) break;
    pos = end;
    ++j;
  }
  return acc / T(log.t[k + 1] - log.t[k]);
}

/// The command u ∈ [0, 1] at which four rotors carry the weight:
/// 4 (c0 + c1 u + c2 u²) = m g; NaN when no u in [0, 1] does.
double hover_command(const QuadParams& p);
/// RMS (m/s²) of m⁻¹ Σ f_i(a_i) − measured specific force over the segments,
/// a the commands passed through the lag T_m of p (the static thrust curve
/// of p evaluated on the log; used to compare curves).
double thrust_curve_rms(const FlightLog& log, const std::vector<Segment>& segments, const QuadParams& p,
                        double gap_factor = 3.0, double delay = 0.0);
/// The 5th and 95th percentiles of the mean motor command over the samples
/// of the segments where the vehicle hovers: |a_z − g| < accel_tol (m/s²)
/// and |ω| < rate_tol (rad/s). NaNs when there are fewer than 100 such samples.
std::pair<double, double> hover_command_range(const FlightLog& log, const std::vector<Segment>& segments, double g,
                                              double accel_tol = 1.0, double rate_tol = 0.5);

/// The robustified, whitened output-error residuals of one segment (4 per
/// sample: gyro x, y, z, specific force z) at x = [segment state (ω, actuator
/// states), values of options.free in order], and, when `jacobian` is not
/// null, their autodiff Jacobian with respect to x (for tests and diagnostics).
void segment_residuals(const FlightLog& log, const Segment& segment, const IdentificationOptions& options,
                       const Vec4<double>& sigma, const std::vector<double>& x, std::vector<double>* residuals,
                       Eigen::MatrixXd* jacobian);

}  // namespace qcd::design
