#pragma once
/// Gain synthesis (issue 5): nonlinear least squares in Ceres over the gains
/// of one controller of SPEC §5 (kp, ki, kd, kf, λ, k, γ, η per channel, and
/// for PFOID-SMC-BS the fractional orders a, b shared by all channels), with
/// residuals sampled along simulated closed-loop runs of several scenarios
/// and derivatives by automatic differentiation (ceres::Jet) through the whole
/// simulation. The nominal inequalities of SPEC §8 hold at every iterate by
/// construction (see Parameterisation).
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"
#include "core/controllers/controller.hpp"
#include "core/disturbance_model.hpp"
#include "core/euler_model.hpp"
#include "core/metrics.hpp"
#include "core/simulate.hpp"
#include "core/trajectories.hpp"

namespace qcd::design {

/// The per-channel gains synthesis may free (names as in case files).
enum class Gain { kp, ki, kd, kf, lambda, k, gamma, eta };
inline constexpr int kGainCount = 8;
inline constexpr std::array<std::string_view, kGainCount> kGainNames = {"kp", "ki", "kd", "kf",
                                                                        "lambda", "k", "gamma", "eta"};
/// Parses a gain name; false for anything else.
bool parse_gain(std::string_view text, Gain* out);
/// Whether the law of `type` uses the gain (SMC-BS: λ, k, η; PID-SMC: kp, ki,
/// kd, λ, k; PFOID-SMC-BS: all).
bool gain_used(ControllerType type, Gain g);

template <class T>
T& gain_ref(ChannelGains<T>& g, Gain which) {
  switch (which) {
    case Gain::kp: return g.kp;
    case Gain::ki: return g.ki;
    case Gain::kd: return g.kd;
    case Gain::kf: return g.kf;
    case Gain::lambda: return g.lambda;
    case Gain::k: return g.k;
    case Gain::gamma: return g.gamma;
    case Gain::eta: return g.eta;
  }
  return g.kp;
}
template <class T>
T gain_value(const ChannelGains<T>& g, Gain which) {
  return gain_ref(const_cast<ChannelGains<T>&>(g), which);
}

/// One gain or order: free or fixed (at the initial configuration's value),
/// with bounds on its value.
struct ParameterBound {
  bool free = false;
  double lower = 0.0;
  double upper = std::numeric_limits<double>::infinity();
};

/// What is optimised and within which limits. The initial configuration
/// gives the starting values of free gains and the values of fixed ones.
struct ParameterSpace {
  ControllerConfig<double> initial;
  std::array<std::array<ParameterBound, kGainCount>, kChannelCount> gains{};  ///< [channel][Gain]
  ParameterBound order_a{false, 0.05, 0.99}, order_b{false, 0.05, 0.99};     ///< shared by all channels
  /// Keep the SPEC §8 nominal inequalities λ > (1+margin)/(β kd) and
  /// k > (1+margin) d⁺/β at every iterate (β of the nominal vehicle).
  bool enforce_stability = true;
  double margin = 0.05;
  Vec6<double> d_plus = Vec6<double>::Zero();  ///< d⁺ per channel (SPEC §8), e.g. from `qcd bound`

  /// Every bound ordered, every fixed value inside its bounds, the
  /// stability set nonempty, orders inside (0, 1), at least one free
  /// parameter; otherwise false with one message naming channel and gain.
  bool is_valid(std::string* error) const;
};

/// A raw parameter vector ↔ a controller configuration.
///  - gains without a stability role, and the orders: the value itself, with
///    Ceres bounds [lower, upper];
///  - k (β is nominal, a constant): the value, lower bound raised to
///    max(lower, (1+margin)·d⁺/β);
///  - kd when λ is fixed: the value, lower bound raised to (1+margin)/(β λ);
///  - λ when free: λ = λmin(kd) + (upper − λmin(kd))·sigmoid(ρ) (finite upper)
///    or λmin(kd) + softplus(ρ) (no upper), λmin(kd) = max(lower,
///    (1+margin)/(β kd)): every ρ gives a λ inside its bounds satisfying the
///    inequality strictly; kd's lower bound is raised so that λmin(kd) < upper.
class Parameterisation {
 public:
  /// Throws std::invalid_argument when !space.is_valid().
  explicit Parameterisation(const ParameterSpace& space);

  int size() const { return int(entries_.size()); }
  /// "phi.kp", …, "a", "b".
  std::vector<std::string> names() const;
  /// The raw vector of the initial configuration (free values projected into
  /// their bounds and λ lifted above its stability bound where needed).
  std::vector<double> initial_raw() const;
  /// Ceres bounds of the raw vector (±inf: none).
  std::vector<double> raw_lower() const;
  std::vector<double> raw_upper() const;
  /// The configuration at a raw vector.
  template <class T>
  ControllerConfig<T> config(const T* raw) const;
  /// The gain/order values of the free parameters at a raw vector (same order as names()).
  std::vector<double> values(const double* raw) const;
  /// d values / d raw (diagonal except λ's dependence on kd), row-major size()×size().
  std::vector<double> value_jacobian(const double* raw) const;
  const ParameterSpace& space() const { return space_; }

 private:
  enum class Kind { direct, lambda_stable, order_a, order_b };
  struct Entry {
    Kind kind;
    int channel = 0;
    Gain gain = Gain::kp;
    double lower = 0.0, upper = 0.0;  ///< bounds on the value (after stability tightening)
    int kd_index = -1;                ///< lambda_stable: index of the channel's free kd, or −1 (fixed)
  };
  template <class T>
  T lambda_of(const Entry& e, const T& rho, const T& kd) const;
  double lambda_floor(const Entry& e, double kd) const;

  ParameterSpace space_;
  Vec6<double> beta_ = Vec6<double>::Ones();
  std::vector<Entry> entries_;
};

/// SPEC §11 requirements the synthesis cost penalises (the design loop's
/// translation of settle(signal, tol, by) on a channel): a hinge residual,
/// zero while the run keeps |e_c| ≤ target after the deadline, else
/// (|e_c| − target)/band, time-weighted like the tracking residuals.
struct SettlePenalty {
  int channel = 0;      ///< kChPhi … kChY
  double band = 0.0;    ///< the requirement's tol·|step| in the channel's units (> 0)
  double target = 0.0;  ///< the error the cost aims under, 0 < target ≤ band
  double after = 0.0;   ///< the settling deadline (s)
};

/// One closed-loop run the cost is summed over.
struct DesignScenario {
  std::string name;
  /// The simulated vehicle (may differ from the controller's nominal one), with
  /// whichever of SPEC §2's lags it has: the `paper` preset is the seed's
  /// speed-lag plant (thrust as commanded); `motor_lag` > 0 lags the thrust.
  QuadParams plant;
  ReferenceTrajectory trajectory = StepTrajectory(Vec3<double>::Zero(), Vec3<double>::Zero(), 0.0);
  DisturbanceOptions disturbances;
  SimOptions sim;  ///< the run as evaluated (before/after metrics); design uses SynthesisOptions::dt_ctrl
  Vec12<double> x0 = Vec12<double>::Zero();
  double weight = 1.0;
  std::vector<SettlePenalty> settle;  ///< weighted by ResidualWeights::requirements
};

/// Residual weights (SPEC §7 quantities, squared and time-averaged):
/// cost = ½ Σ_scenarios w_s Σ_c [ w_c·mean(e_c²) + w_u·mean(u_c²) + w_ch·∫u̇_c² dt / T ].
struct ResidualWeights {
  Vec6<double> tracking = Vec6<double>::Ones();  ///< per channel [φ, θ, ψ, z, x, y]
  double effort = 0.0;      ///< on the channel laws' outputs (uφ, uθ, uψ in N, N·m; az, ax, ay in m/s²)
  double chattering = 0.0;  ///< on their rate of change (quadratic variation per second)
  /// Divide each scenario's mean e_c² by that channel's RMSE in the design
  /// run at the starting gains, r0 (floored at kNormalisationFloor times the
  /// largest r0 of all scenarios): the tracking part of the cost,
  /// Σ w_c·RMSE_c²/r0_c, then has the gradient of 2 Σ w_c·RMSE_c at the start
  /// — least squares aimed at the summed RMSE of the reports rather than at
  /// the summed squares, which a few large-error channels dominate.
  bool normalise_tracking = false;
  /// On each scenario's SettlePenalty residuals (0: the penalties are off).
  double requirements = 0.0;
};
inline constexpr double kNormalisationFloor = 0.01;

/// The interpolation of the projected line search Ceres runs on bounded
/// problems (every synthesis and fit): cubic (Ceres' default) asks a Jacobian
/// — a whole Jet run — at every trial step; quadratic only costs (double runs).
enum class LineSearch { cubic, quadratic };

struct SynthesisOptions {
  ParameterSpace space;
  std::vector<DesignScenario> scenarios;
  ResidualWeights weights;
  /// The design runs: controller period (0: each scenario's own), switching
  /// function (sign is replaced by the boundary layer during design: a
  /// smooth tanh of width `boundary_layer`), SOE tolerance of the operators.
  double dt_ctrl = 0.0;
  double boundary_layer = 0.0;  ///< 0: the controller's own Φ
  double fractional_tolerance = 1e-5;
  int samples = 400;            ///< residual samples per scenario and channel (subsampling of the run)
  int max_iterations = 50;
  double function_tolerance = 1e-6;
  int num_threads = 2;
  bool check_gradient = true;   ///< compare the AD Jacobian with central differences at the first iterate
  LineSearch line_search = LineSearch::cubic;
  bool progress = false;        ///< one line per iteration on stderr
  const std::atomic<bool>* interrupt = nullptr;  ///< true: stop, keeping the best iterate (partial)

  bool is_valid(std::string* error) const;
};

/// SPEC §7 metrics of one double run at the scenario's own settings.
struct ScenarioEvaluation {
  std::string name;
  SimResult result;
  std::array<ChannelMetrics, kChannelCount> metrics;
  double summed_rmse = 0.0;  ///< Σ over the six channels (m and rad); inf when diverged
};

/// One row of the SPEC §8 nominal check.
struct Inequality {
  int channel = 0;
  std::string text;   ///< e.g. "lambda > 1/(beta kd)"
  double value = 0.0; ///< left side
  double bound = 0.0; ///< right side
  bool holds() const { return value > bound; }
  double margin() const { return bound > 0.0 ? value / bound - 1.0 : std::numeric_limits<double>::infinity(); }
};
std::vector<Inequality> nominal_inequalities(const ControllerConfig<double>& config, const Vec6<double>& d_plus);

struct IterationRecord {
  int iteration = 0;
  double cost = 0.0, gradient_norm = 0.0, step_norm = 0.0, seconds = 0.0;
  bool successful = true;
};

/// The central-difference check of the Jacobian at the first iterate.
struct GradientCheck {
  bool done = false;
  double worst_relative_difference = 0.0;  ///< max over parameters of ‖J_ad,j − J_fd,j‖ / ‖J_fd,j‖
  std::string worst_parameter;
  double seconds = 0.0;
};

struct SynthesisSummary {
  ControllerConfig<double> initial, final;  ///< as evaluated (the case's switching and dt)
  std::vector<std::string> names;           ///< free parameters
  std::vector<double> initial_values, final_values;
  double initial_cost = 0.0, final_cost = 0.0;
  std::vector<IterationRecord> iterations;
  GradientCheck gradient_check;
  std::vector<ScenarioEvaluation> before, after;
  std::vector<Inequality> inequalities_before, inequalities_after;
  bool partial = false;   ///< stopped by the interrupt flag: final is the best iterate reached
  bool usable = false;    ///< Ceres ended with a usable solution
  std::string termination;  ///< Ceres' termination type and message
  std::string full_report;  ///< ceres::Solver::Summary::FullReport()
  int jet_size = 0;         ///< derivative width of the Jets used
  double seconds = 0.0;
  /// The common status (core/status.hpp); `usable` says whether Ceres' answer is.
  Termination status() const {
    return termination.rfind("invalid options", 0) == 0 ? Termination::invalid_options
           : partial                                    ? Termination::interrupted
                                                        : Termination::completed;
  }
};

/// Runs the synthesis. Invalid options: usable = false, termination
/// "invalid options: …", nothing run.
SynthesisSummary synthesize(const SynthesisOptions& options);

/// SPEC §7 metrics of a scenario under a configuration (double, at the
/// scenario's own dt): attitude channels of a step trajectory are scored as
/// regulation about 0, as app/closed_loop_case does.
ScenarioEvaluation evaluate_scenario(const ControllerConfig<double>& config, const DesignScenario& scenario);

/// The Jet width used for `free_parameters` derivatives (0 when too many).
int jet_size_for(int free_parameters);
inline constexpr int kMaxFreeParameters = 50;

// ---------------------------------------------------------------------------

namespace detail {
template <class T>
T sigmoid(const T& x) {
  using std::exp;
  return T(1.0) / (T(1.0) + exp(-x));
}
template <class T>
T softplus(const T& x) {
  using std::exp;
  using std::log1p;
  return value_of(x) > 30.0 ? x : T(log1p(exp(x)));
}
}  // namespace detail

template <class T>
T Parameterisation::lambda_of(const Entry& e, const T& rho, const T& kd) const {
  const T floor = smax(T(e.lower), T((1.0 + space_.margin) / (beta_(e.channel) * kd)));
  if (std::isfinite(e.upper)) return floor + (T(e.upper) - floor) * detail::sigmoid(rho);
  return floor + detail::softplus(rho);
}

template <class T>
ControllerConfig<T> Parameterisation::config(const T* raw) const {
  ControllerConfig<T> c = space_.initial.template cast<T>();
  for (int i = 0; i < size(); ++i) {
    const Entry& e = entries_[std::size_t(i)];
    switch (e.kind) {
      case Kind::direct: gain_ref(c.gains[e.channel], e.gain) = raw[i]; break;
      case Kind::order_a:
        for (auto& g : c.gains) g.a = raw[i];
        break;
      case Kind::order_b:
        for (auto& g : c.gains) g.b = raw[i];
        break;
      case Kind::lambda_stable: break;
    }
  }
  for (int i = 0; i < size(); ++i) {
    const Entry& e = entries_[std::size_t(i)];
    if (e.kind != Kind::lambda_stable) continue;
    const T kd = c.type == ControllerType::smc_bs ? T(1.0) : T(c.gains[e.channel].kd);
    c.gains[e.channel].lambda = lambda_of(e, raw[i], kd);
  }
  return c;
}

}  // namespace qcd::design
