#pragma once
/// The closed-loop parts of a case file: `controller:` as a mapping, the
/// `trajectory`, `disturbances` and `reproduction` sections (SPEC §3–§5), and
/// running such a case into a record with its SPEC §7 metrics.
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/controller_file.hpp"
#include "core/closed_loop.hpp"
#include "core/controllers/controller.hpp"
#include "core/disturbance_model.hpp"
#include "core/metrics.hpp"
#include "core/trajectories.hpp"
#include "reports/closed_loop_plots.hpp"

namespace qcd::app {

class YamlReader;
struct Case;

/// Where a case sits in the seed's tables (`reproduction:` section), for
/// `qcd reproduce`; SPEC §10 reproduction.json fields.
struct ReproductionTag {
  int table = 3;                  ///< 3 (trajectory 1) or 4 (helix RMSE)
  std::string scenario;           ///< "trajectory1" | "trajectory2"
  std::string condition = "nominal";  ///< "nominal" | "wind"
  int uncertainty = 0;            ///< percent mass change of the plant: 0, 20, −20
};

/// Everything a closed-loop case adds to the common part of a Case.
struct ClosedLoopSpec {
  ControllerConfig<double> controller;
  ReferenceTrajectory trajectory = StepTrajectory(Vec3<double>::Zero(), Vec3<double>::Zero(), 0.0);
  DisturbanceOptions disturbances;
  MetricOptions metrics;
  std::optional<ReproductionTag> reproduction;
  std::vector<std::string> warnings;  ///< e.g. the boundary-layer warning of SPEC §5
  /// The controller file flown (`controller: PATH`, SPEC §14), when the case names one.
  std::optional<ControllerFile> file;
};

/// Reads `controller` (a mapping with `type` one of pfoid_smc_bs, pid_smc,
/// smc_bs), `trajectory`, `disturbances` and `reproduction` from the case's
/// root mapping. `plant` is the case's vehicle (the default nominal vehicle).
/// Throws InputError naming file, line and key.
/// With `file` (the case's `controller: PATH`), the controller is the file's, whole.
ClosedLoopSpec read_closed_loop(const YamlReader& root, const QuadParams& plant, double dt_ctrl,
                                const std::string& base_dir, const ControllerFile* file = nullptr);

/// A run of a closed-loop case: the record, its status and per-channel metrics.
struct ClosedLoopOutcome {
  SimResult result;
  ClosedLoopRecord record;
  std::array<ChannelMetrics, kChannelCount> metrics;  ///< indexed by Channel
};

/// Runs a closed-loop case (c.closed_loop must be set) in double.
ClosedLoopOutcome run_closed_loop_case(const Case& c);

/// A run of a closed-loop case that keeps nothing per step (issue 19): `observe`
/// sees every control instant once (to stream the trajectory to disk); the
/// metrics are those run_closed_loop_case() computes, bit for bit, measured
/// in a second, identical run (core/metrics_stream.hpp: SPEC §7's bands need
/// the run's end). No metrics (metrics_valid false) when the run diverged or
/// was interrupted (c.sim.interrupt).
struct StreamedOutcome {
  SimResult result;
  std::array<ChannelMetrics, kChannelCount> metrics;
  bool metrics_valid = false;
};
StreamedOutcome stream_closed_loop_case(const Case& c, const std::function<void(const ClosedLoopView<double>&)>& observe);

/// The signals of a run for the plots (reports/closed_loop_plots.hpp), with `label` as its legend.
reports::RunSignals run_signals(const ClosedLoopRecord& record, const std::string& label);

/// Which of SPEC §2's plants a vehicle is, for reports and summaries: the
/// speed-lag plant of ideal rotors (thrust as commanded) or a motor lag.
std::string plant_description(const QuadParams& p);

/// summary.json's per-channel metrics (SPEC §7, §10): null where a metric does not exist.
nlohmann::json metrics_json(const std::array<ChannelMetrics, kChannelCount>& metrics);
/// summary.json's status fields (SPEC §10) of a run with `metrics`.
nlohmann::json summary_json(const SimResult& r, const nlohmann::json& metrics);
/// The terminal's metrics table of `qcd simulate`, every cell with its unit.
std::string metrics_table(const std::array<ChannelMetrics, kChannelCount>& metrics);

/// SPEC §10 trajectory.csv columns of an open-loop run: t, the 12 states, u, Ω.
std::vector<std::string> open_loop_columns();
/// SPEC §10 trajectory.csv columns of a closed-loop run.
std::vector<std::string> closed_loop_columns();
/// The row of one control instant in closed_loop_columns() order (what
/// closed_loop_rows() gives for the same instant of a record).
void closed_loop_row(const ClosedLoopView<double>& v, std::vector<double>* row);
/// One row per control instant in closed_loop_columns() order.
std::vector<std::vector<double>> closed_loop_rows(const ClosedLoopRecord& record);

}  // namespace qcd::app
