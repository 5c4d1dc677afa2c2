#pragma once
/// The motor-lag sweep of SPEC §2 and §9 item 8: the same closed-loop cases
/// flown on the seed's plant (thrust as commanded, speed lag only) and with a
/// physical motor lag T_m, to show where the x/y switching terms turn into a
/// limit cycle. Used by `qcd reproduce` (the seed's gains) and `qcd design`
/// (the starting and the designed gains).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "core/metrics.hpp"
#include "core/simulate.hpp"
#include "reports/document.hpp"

namespace qcd::app {

/// The motor lags of the reproduction's sweep (s): 0 is the seed's plant.
inline const std::vector<double> kMotorLagGrid = {0.0, 0.002, 0.005, 0.010, 0.020, 0.030, 0.050};

/// One flown case of the sweep.
struct LagSweepRun {
  std::string group;       ///< e.g. "trajectory 1" or "helix"
  std::string controller;  ///< the seed's name (PFOIDSMCBS, SMCBS, PIDSMC)
  double motor_lag = 0.0;  ///< T_m (s); 0: the speed-lag plant
  bool done = false;       ///< false when interrupted before it ran
  SimResult result;
  std::array<ChannelMetrics, kChannelCount> metrics;  ///< empty when diverged

  /// Inside the 2 % band in x, y and z at the end (a settling time exists), not diverged.
  bool settled() const;
};

struct LagSweep {
  std::vector<double> lags;
  std::vector<std::string> groups;       ///< in report order
  std::vector<std::string> group_notes;  ///< what each group's runs are (disturbances)
  std::vector<std::string> controllers;  ///< the cases' labels, in the order first flown
  std::vector<LagSweepRun> runs;
  bool interrupted = false;

  const LagSweepRun* find(const std::string& group, const std::string& controller, double motor_lag) const;
  /// The largest T_m of the grid up to which every run of the group and
  /// controller settled (nullopt: not even T_m = 0).
  std::optional<double> largest_settling_lag(const std::string& group, const std::string& controller) const;
};

/// A group of the sweep: named cases (one per controller, seed names) flown
/// at every lag with the note describing them.
struct LagSweepGroup {
  std::string name, note;
  std::vector<std::pair<std::string, Case>> cases;  ///< (controller, case)
};

/// The case flown with motor lag T_m on ideal rotors (T_m = 0: the case's own
/// speed-lag plant, unchanged).
Case with_motor_lag(Case c, double motor_lag);
/// The case with every disturbance off (aerodynamic, sensor, external, wind, noise).
Case without_disturbances(Case c);

/// Runs every group at every lag on `threads` threads; stops early (marking
/// runs not done) when the interrupt flag is raised. Progress on stderr.
LagSweep run_motor_lag_sweep(const std::vector<LagSweepGroup>& groups, const std::vector<double>& lags, int threads);

/// motor_lag.json: every run with its status, x/y/z residual oscillation,
/// settling times and RMSE (null where diverged), and each controller's
/// largest settling lag.
nlohmann::json motor_lag_json(const LagSweep& sweep);

/// The report section: tables per group, the largest settling T_m, and a
/// figure of the x/y residual oscillation against T_m per controller
/// (written into out_dir/figures when `plots`).
/// `flown` says which gains fly (the reproduction's: "with the seed's gains").
void report_motor_lag_sweep(const LagSweep& sweep, const std::filesystem::path& out_dir, bool plots,
                            reports::Document* doc, std::vector<std::string>* notes,
                            const std::string& flown = "with the seed's gains");

}  // namespace qcd::app
