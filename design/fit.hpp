#pragma once
/// Fitting gains and fractional orders to a recorded closed-loop response
/// (issue 5, `qcd synthesize --fit DATA.csv`): the simulated closed loop,
/// started from the first recorded state and driven by the recorded
/// reference, should reproduce the recorded states. Residuals are state
/// differences weighted by 1/σ; the uncertainty of the fitted values comes
/// from ceres::Covariance (Gauss–Newton, scaled by the residual variance
/// unless the σ are declared exact).
#include <array>
#include <atomic>
#include <limits>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "design/synthesize.hpp"

namespace qcd::design {

/// A recorded response: one entry per sample, times strictly increasing.
struct FitData {
  std::vector<double> t;              ///< s (any origin; the first sample is t = 0 of the simulation)
  std::vector<Vec12<double>> states;  ///< the 12 states of SPEC §1 (unfitted ones may hold anything finite)
  std::size_t size() const { return t.size(); }
};

struct FitOptions {
  ParameterSpace space;  ///< what is fitted; `initial` is the starting guess (enforce_stability usually off)
  QuadParams plant;      ///< the simulated vehicle
  ReferenceTrajectory reference = StepTrajectory(Vec3<double>::Zero(), Vec3<double>::Zero(), 0.0);
  DisturbanceOptions disturbances;  ///< modelled disturbances of the experiment (usually none)
  SimOptions sim;                   ///< dt_ctrl and substeps; the duration follows the data
  FitData data;
  std::vector<int> states;          ///< fitted state indices (SPEC §1 order); empty: all 12
  std::array<double, 12> sigma;     ///< per state, the residual scale (> 0)
  bool sigma_known = false;         ///< true: σ are the noise levels (covariance not rescaled)
  int max_iterations = 50;
  double function_tolerance = 1e-10;
  LineSearch line_search = LineSearch::cubic;  ///< design/synthesize.hpp
  int num_threads = 2;
  bool check_gradient = true;
  bool progress = false;
  const std::atomic<bool>* interrupt = nullptr;

  FitOptions() { sigma.fill(1.0); }
  /// Data sizes, finite values, increasing times, at least two samples, valid σ and space.
  bool is_valid(std::string* error) const;
};

struct FitSummary {
  std::vector<std::string> names;
  std::vector<double> initial_values, values;
  std::vector<double> std;      ///< standard deviations of `values` (NaN when the covariance failed)
  bool covariance_ok = false;
  double residual_scale = 1.0;  ///< σ̂ factor applied to the covariance (1 when sigma_known)
  double initial_cost = 0.0, final_cost = 0.0;
  double rms_residual = 0.0;    ///< sqrt(2 cost / residuals), in units of σ
  int residuals = 0;
  std::vector<IterationRecord> iterations;
  GradientCheck gradient_check;
  ControllerConfig<double> final;
  bool partial = false, usable = false;
  std::string termination, full_report;
  int jet_size = 0;
  double seconds = 0.0;
  /// The common status (core/status.hpp); `usable` says whether Ceres' answer is.
  Termination status() const {
    return termination.rfind("invalid options", 0) == 0 ? Termination::invalid_options
           : partial                                    ? Termination::interrupted
                                                        : Termination::completed;
  }
};

/// Invalid options: usable = false, termination "invalid options: …", nothing run.
FitSummary fit(const FitOptions& options);

}  // namespace qcd::design
