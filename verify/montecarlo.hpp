#pragma once
/// Monte Carlo campaigns (issue 20, `qcd montecarlo`): runs drawn from the
/// same uncertainty the falsification searches (FalsifyOptions::space: the
/// box of parameters, disturbances and initial offsets), each flown in
/// double; per run the SPEC §7 metrics and the exact robustness of every
/// requirement; per requirement the failure probability with its
/// Clopper–Pearson interval.
///
/// Sampling is seeded (FalsifyOptions::seed): a scrambled Sobol sequence
/// (verify::sobol_points, low discrepancy: failure fractions converge like
/// 1/N on smooth boundaries, but the Clopper–Pearson interval assumes
/// independent draws and is then conservative) or pseudo-random uniform
/// draws (std::mt19937_64, the interval's own assumption). Runs land at their
/// index: the results do not depend on the thread count.
#include <array>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "core/metrics.hpp"
#include "core/status.hpp"
#include "verify/falsify.hpp"

namespace qcd::verify {

enum class Sampling { sobol, random };

struct MonteCarloOptions {
  FalsifyOptions base;  ///< scenario, requirements, envelope, space, seed, threads, interrupt
  long runs = 1000;
  Sampling sampling = Sampling::sobol;
  /// How each run's SPEC §7 metrics are measured (the case's `metrics:`).
  MetricOptions metrics;
  /// Called on rank 0 as runs finish, from one thread at a time.
  std::function<void(long done, long total)> progress;
  bool is_valid(std::string* error) const;
};

struct MonteCarloRun {
  std::vector<double> x;  ///< the point as flown, per dimension
  bool physical = true;   ///< false: its inertias break the triangle inequalities (not flown)
  bool flown = false;     ///< false: not physical, or the campaign was interrupted first
  SimStatus status = SimStatus::ok;
  double diverged_at = 0.0;
  std::vector<double> robustness;  ///< per requirement (−inf: diverged before it was met)
  std::array<ChannelMetrics, kChannelCount> metrics;  ///< empty when diverged
  /// A requirement fails when its robustness is < 0; a diverged run fails all.
  bool fails(std::size_t r) const { return flown && !(robustness[r] >= 0.0); }
};

/// The exact (Clopper–Pearson) two-sided interval of a binomial proportion:
/// `failures` of `n` independent trials, confidence 1 − α (Boost.Math's
/// inverse incomplete beta). n = 0 gives [0, 1].
struct ProportionInterval {
  double lower = 0.0, upper = 1.0;
};
ProportionInterval clopper_pearson(long failures, long n, double confidence = 0.95);

struct MonteCarloSummary {
  Termination termination = Termination::completed;
  std::string message;  ///< invalid options: what is wrong
  std::vector<MonteCarloRun> runs;  ///< every drawn point, in draw order
  long flown = 0, unphysical = 0;
  double seconds = 0.0;
  bool partial() const { return termination == Termination::interrupted; }
  bool is_valid() const { return termination != Termination::invalid_options; }
  /// Runs that fail requirement r, among the flown ones.
  long failures(std::size_t r) const;
};

MonteCarloSummary monte_carlo(const MonteCarloOptions& options);

/// The points a campaign draws (before the physical check), per dimension.
std::vector<std::vector<double>> monte_carlo_points(const MonteCarloOptions& options);

}  // namespace qcd::verify
