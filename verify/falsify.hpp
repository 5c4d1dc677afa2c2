#pragma once
/// Falsification of requirements (SPEC §11): the smallest robustness of each
/// requirement over a search space of uncertain parameters, disturbances and
/// initial offsets, for one closed-loop scenario.
///
/// The search, for a budget in simulations and seconds:
///  1. a screen: the space's centre and `screen` points of a Sobol sequence
///     with a seeded Cranley–Patterson shift, flown in double on up to
///     `threads` threads (each run lands at its index: the results do not
///     depend on the thread count);
///  2. per requirement, local descents from its `starts` best screen points
///     that are not already −∞ (a diverged run is the worst possible):
///     Ipopt (bounds only, limited-memory Hessian, one solve at a time:
///     Ipopt 3.11's MUMPS is not thread-safe) on the smooth robustness of
///     that requirement (soft min/max, temperature τ) with its exact
///     gradient from one Jet run of the whole simulation per evaluation,
///     over the differentiable dimensions (the others stay at the start);
///     every point the descent evaluates is re-scored exactly in double.
/// Reported robustness is always the exact one of a double run.
///
/// Differentiable: the vehicle's m, Jxx, Jyy, Jzz, Jr, T_m (through the
/// plant), s_en, A_ae, the phases of the periodic terms, the gust's peak,
/// and initial offsets. Searched by the
/// screen only: l, kf, km (they move the rotor layout), A_sn (the noise
/// draws are not smooth in it), the gust's start and heading.
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/controllers/controller.hpp"
#include "core/disturbance_model.hpp"
#include "core/param_registry.hpp"
#include "core/requirements.hpp"
#include "core/run_signals.hpp"
#include "core/simulate.hpp"
#include "core/status.hpp"
#include "core/trajectories.hpp"

namespace qcd::verify {

/// The closed loop to falsify (what `qcd simulate` flies for a case).
struct FalsifyScenario {
  QuadParams plant;                     ///< the simulated vehicle (the controller keeps its own nominal)
  ControllerConfig<double> controller;
  ReferenceTrajectory trajectory = StepTrajectory(Vec3<double>::Zero(), Vec3<double>::Zero(), 0.0);
  DisturbanceOptions disturbances;
  SimOptions sim;
  Vec12<double> x0 = Vec12<double>::Zero();
};

/// One coordinate of the search space.
struct SearchDimension {
  enum class Kind { parameter, initial_offset, gust_heading };
  Kind kind = Kind::parameter;
  Param param = Param::m;  ///< Kind::parameter: the registry parameter (its value replaces the scenario's)
  int state = -1;          ///< Kind::initial_offset: the state (StateIndex) offset from x0
  double lower = 0.0, upper = 0.0;  ///< gust_heading: degrees from +x toward +y

  std::string name() const;  ///< "m", "x0.x", "gust_heading"
  std::string unit() const;
  bool differentiable() const;
};

struct NamedRequirement {
  std::string name;
  Requirement formula;
};

/// The index of the requirement named "envelope" in `list`; when there is
/// none, `envelope: always (envelope >= 0)` (X never left) is appended.
std::size_t ensure_envelope_requirement(std::vector<NamedRequirement>* list);

struct FalsifyProgress {
  std::string stage;  ///< "screen" or "descent <requirement>"
  long simulations = 0;
  double seconds = 0.0;
  double best = 0.0;  ///< the lowest robustness found so far over all requirements
};

struct FalsifyOptions {
  FalsifyScenario scenario;
  std::vector<NamedRequirement> requirements;
  std::optional<StateEnvelope> envelope;  ///< the X that the `envelope` signal measures
  std::vector<SearchDimension> space;
  /// Points flown in the screen after the centre and before the Sobol
  /// points, each with its source ("corner", "witness …").
  std::vector<std::pair<std::string, std::vector<double>>> extra_points;
  int screen = 64;             ///< Sobol points (plus the centre and the extra points)
  int starts = 2;              ///< local descents per requirement
  int iterations = 15;         ///< Ipopt iterations per descent
  long max_simulations = 400;  ///< double and Jet runs together
  double time_limit = 600.0;   ///< s
  double temperature = 1e-3;   ///< τ of the smooth robustness (robustness units)
  /// > 0: the descents' Jet runs replace a sign(·) switching function by
  /// tanh(·/Φ) with this Φ (a smoothed surrogate: the gradient through a
  /// chattering sign is no guide — on the demo the descents then reach
  /// settle_x = −0.205 instead of −0.150, bench/RESULTS.md); the points they
  /// reach are scored on the case's own controller. 0: the case's
  /// controller in the Jet runs too.
  double surrogate_layer = 0.1;
  unsigned long seed = 1;
  int threads = 2;             ///< of the screen (results do not depend on it)
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const FalsifyProgress&)> progress;

  /// False with every problem in *error: an empty or inverted dimension, a
  /// parameter no scenario has (wind without a gust), a sign constraint
  /// broken on the box, an impossible inertia box, no requirement.
  bool is_valid(std::string* error) const;
};

/// One evaluated point.
struct FalsifyPoint {
  std::vector<double> x;           ///< per dimension
  std::vector<double> robustness;  ///< per requirement (exact; −inf when diverged before it was met)
  SimStatus status = SimStatus::ok;
  double diverged_at = 0.0;
  std::string source;              ///< "centre", "sobol", "descent <requirement>"
  long simulation = 0;             ///< 1-based count when it was flown
  double seconds = 0.0;            ///< when its run ended, from the start of the search
};

struct RequirementOutcome {
  std::string name, formula;
  double worst = 0.0;         ///< the lowest exact robustness found
  std::size_t point = 0;      ///< index into FalsifySummary::points
  bool counterexample = false;  ///< worst < 0 (or −inf)
  long first_counterexample_simulation = 0;  ///< 0: none found
  double first_counterexample_seconds = 0.0;
  double screen_best = 0.0;   ///< the screen's lowest, before the descents
  int descents = 0;
};

struct FalsifySummary {
  Termination termination = Termination::completed;
  std::string message;  ///< why it ended (invalid options: what is wrong)
  std::vector<RequirementOutcome> requirements;
  std::vector<FalsifyPoint> points;  ///< every run, in the order flown
  long simulations = 0, jet_simulations = 0;
  long skipped_unphysical = 0;  ///< screen points not flown: their inertias break the triangle inequalities
  double seconds = 0.0;
  bool partial() const { return termination == Termination::interrupted; }
  Termination status() const { return termination; }
  bool is_valid() const { return termination != Termination::invalid_options; }
  /// One line per requirement: worst robustness, counterexample, where found.
  std::string brief_report() const;
};

FalsifySummary falsify(const FalsifyOptions& options);

/// The point as flown: a motor lag T_m in (0, h), h the integration step
/// dt_ctrl/substeps, is flown as T_m = 0 (RK4 does not resolve a lag shorter
/// than its step and goes unstable below h/2.785; the plant without motor
/// lag is the limit T_m → 0). Every reported point is a flown one.
std::vector<double> flown_point(const FalsifyOptions& options, std::vector<double> x);

/// Whether the point's vehicle can exist (the inertia triangle inequalities, SPEC §8).
bool physical_point(const FalsifyOptions& options, const std::vector<double>& x);

/// The scenario with a point of the space applied.
FalsifyScenario scenario_at(const FalsifyOptions& options, const std::vector<double>& x);

/// The exact robustness of every requirement at a point (one double run).
FalsifyPoint evaluate_at(const FalsifyOptions& options, const std::vector<double>& x);

/// Flies the scenario at a point in double, recording every signal.
SimResult record_at(const FalsifyOptions& options, const std::vector<double>& x, ClosedLoopRecord* record);

/// evaluate_at() and record_at() from one flight (a Monte Carlo run needs
/// both): the same robustness and the same record, bit for bit.
FalsifyPoint evaluate_and_record_at(const FalsifyOptions& options, const std::vector<double>& x,
                                    ClosedLoopRecord* record, SimResult* result);

/// The smooth robustness of requirement `r` at x and its gradient over the
/// differentiable dimensions (others 0), from Jet runs (one per 8 such
/// dimensions); *exact_value, when given, is the exact robustness of the
/// Jet run's values. False when the run diverged.
bool smooth_robustness_at(const FalsifyOptions& options, std::size_t r, const std::vector<double>& x, double* value,
                          std::vector<double>* gradient, double* exact_value = nullptr);

/// `count` points of a box from a Sobol sequence (Boost.Random's
/// sobol engine, Joe–Kuo directions, the origin skipped) moved by a seeded
/// Cranley–Patterson shift. Only dimensions with lower < upper vary.
std::vector<std::vector<double>> sobol_points(const std::vector<double>& lower, const std::vector<double>& upper,
                                              int count, unsigned long seed);

}  // namespace qcd::verify
