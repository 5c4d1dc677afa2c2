#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/requirements_case.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/interrupt.hpp"
#include "core/open_loop.hpp"
#include "core/simulate.hpp"
#include "reports/closed_loop_plots.hpp"

namespace qcd::app {

namespace {


// One line of the negative-thrust count of `ideal` rotors, or nothing.
std::string negative_thrust_note(const SimResult& r, double dt) {
  if (r.negative_thrust_steps == 0) return {};
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "ideal rotors were asked for a negative thrust in %ld control steps (%.4g s), applied as commanded",
                r.negative_thrust_steps, r.negative_thrust_steps * dt);
  return buf;
}

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

/// trajectory.csv of a run, streamed: every `every`-th control step from the
/// first and the last whatever its index (the metrics use every step).
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::string& path, const std::vector<std::string>& columns, int every, int precision)
      : csv_(path, columns, precision), every_(every) {}
  void add(const std::vector<double>& row) {
    if (k_ % every_ == 0) {
      csv_.row(row);
      last_written_ = true;
    } else {
      last_ = row;
      last_written_ = false;
    }
    ++k_;
  }
  /// Writes the last row if it was skipped, `partial` as a '#' line, and renames the file into place.
  void finish(const std::string& partial) {
    if (!last_written_ && !last_.empty()) csv_.row(last_);
    if (!partial.empty()) csv_.comment("PARTIAL: " + partial);
    csv_.commit();
  }
  long rows() const { return csv_.rows(); }

 private:
  CsvStreamWriter csv_;
  int every_;
  long k_ = 0;
  std::vector<double> last_;
  bool last_written_ = true;
};

/// Refuses up front a trajectory.csv the disk cannot hold (issue 19: what
/// cannot fit is refused with a clear message, never found out half way).
void check_disk_space(const std::string& out_dir, long steps, std::size_t columns, int every, int precision) {
  const double rows = double(steps) / every + 2.0;
  const double bytes = rows * double(columns) * (precision + 7.0);  // sign, point, exponent, comma
  std::error_code ec;
  const std::filesystem::space_info space = std::filesystem::space(out_dir, ec);
  if (ec || bytes < 0.9 * double(space.available)) return;
  char msg[400];
  std::snprintf(msg, sizeof msg,
                "%s/trajectory.csv: about %.3g GB for %.0f rows of %zu columns at %d digits, but %.3g GB are free — "
                "write fewer rows (--every N) or fewer digits (--precision P)",
                out_dir.c_str(), bytes / 1e9, rows, columns, precision, double(space.available) / 1e9);
  throw OutputError(msg);
}

int simulate_open_loop(const Case& c, const std::string& out_dir, int every, int precision) {
  check_disk_space(out_dir, c.sim.steps(), open_loop_columns().size(), every, precision);
  TrajectoryWriter csv(out_dir + "/trajectory.csv", open_loop_columns(), every, precision);
  std::vector<double> row;
  OpenLoopInputs<double> inputs(c.inputs.times, c.inputs.inputs);
  NoDisturbance<double> none;
  const SimResult result = simulate(c.vehicle, c.sim, c.initial_state, inputs, none, [&](const StepView<double>& s) {
    row.clear();
    row.push_back(s.t);
    for (int i = 0; i < 12; ++i) row.push_back(s.state(i));
    for (int i = 0; i < 4; ++i) row.push_back(s.rotors.inputs(i));
    for (int i = 0; i < 4; ++i) row.push_back(s.rotors.speeds(i));
    csv.add(row);
  });
  const std::string partial =
      result.interrupted ? "interrupted by the user (SIGINT or SIGTERM) after " + std::to_string(result.steps) + " steps" : "";
  csv.finish(partial);
  nlohmann::json summary = summary_json(result, nlohmann::json::object());
  summary["plant"] = plant_description(c.vehicle);
  summary["trajectory_rows"] = csv.rows();
  if (every > 1) summary["trajectory_every"] = every;
  if (precision != 17) summary["trajectory_precision"] = precision;
  if (result.interrupted) summary["partial"] = true;
  write_file_atomic(out_dir + "/summary.json", summary.dump(2) + "\n");
  if (result.interrupted) {
    std::printf("%s: PARTIAL — interrupted at t = %.6g s; the trajectory up to then is in %s/trajectory.csv\n",
                c.name.c_str(), result.steps * c.sim.dt_ctrl, out_dir.c_str());
  } else if (result.status == SimStatus::diverged) {
    std::printf("%s: diverged at t = %.6g s (%s); trajectory up to then in %s/trajectory.csv\n", c.name.c_str(),
                result.diverged_at, result.reason.c_str(), out_dir.c_str());
  } else {
    std::printf("%s: ok, %ld steps of %.6g s; final x = %.6g, y = %.6g, z = %.6g m, phi = %.6g, theta = %.6g, psi = %.6g rad%s\n",
                c.name.c_str(), result.steps, c.sim.dt_ctrl, row[1 + kX], row[1 + kY], row[1 + kZ], row[1 + kPhi],
                row[1 + kTheta], row[1 + kPsi], result.saturated ? " (rotors saturated)" : "");
  }
  if (const std::string note = negative_thrust_note(result, c.sim.dt_ctrl); !note.empty()) std::fprintf(stderr, "qcd: %s\n", note.c_str());
  return kExitOk;
}

std::string cell(const std::optional<double>& v) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", *v);
  return buf;
}

}  // namespace

std::vector<std::string> open_loop_columns() {
  std::vector<std::string> cols{"t"};
  for (auto n : kStateNames) cols.emplace_back(n);
  for (auto n : kInputNames) cols.emplace_back(n);
  for (int i = 1; i <= 4; ++i) cols.push_back("omega_" + std::to_string(i));
  return cols;
}

nlohmann::json summary_json(const SimResult& r, const nlohmann::json& metrics) {
  nlohmann::json j;
  j["status"] = r.status == SimStatus::ok ? "ok" : "diverged";
  j["diverged_at"] = r.status == SimStatus::ok ? nlohmann::json(nullptr) : nlohmann::json(r.diverged_at);
  j["diverged_reason"] = r.status == SimStatus::ok ? nlohmann::json(nullptr) : nlohmann::json(r.reason);
  j["saturated"] = r.saturated;
  j["negative_thrust_steps"] = r.negative_thrust_steps;
  j["steps"] = r.steps;
  j["metrics"] = metrics;
  return j;
}

nlohmann::json metrics_json(const std::array<ChannelMetrics, kChannelCount>& metrics) {
  nlohmann::json j = nlohmann::json::object();
  for (int ch : {kChX, kChY, kChZ, kChPhi, kChTheta, kChPsi}) {
    const ChannelMetrics& m = metrics[ch];
    j[std::string(kChannelNames[ch])] = {{"rise_time", optional_json(m.rise_time)},
                                         {"overshoot", optional_json(m.overshoot)},
                                         {"settling_time", optional_json(m.settling_time)},
                                         {"steady_state_error", optional_json(m.steady_state_error)},
                                         {"rmse", optional_json(m.rmse)},
                                         {"control_effort", optional_json(m.control_effort)},
                                         {"chattering", optional_json(m.chattering)},
                                         {"residual_oscillation", optional_json(m.residual_oscillation)}};
  }
  return j;
}

/// The terminal's metrics table: every cell with its unit (issue 19: the
/// overshoot column mixed % of the step with rad of a regulated channel).
std::string metrics_table(const std::array<ChannelMetrics, kChannelCount>& metrics) {
  const auto with_unit = [](const std::optional<double>& v, const char* unit) {
    return v ? cell(v) + " " + unit : std::string("-");
  };
  std::string out;
  char buf[320];
  std::snprintf(buf, sizeof buf, "%-8s %-10s %10s %12s %10s %12s %12s %14s %14s %12s\n", "channel", "kind", "rise",
                "overshoot", "settle", "ss_error", "rmse", "effort", "chattering", "resid_p2p");
  out += buf;
  for (int ch : {kChX, kChY, kChZ, kChPhi, kChTheta, kChPsi}) {
    const ChannelMetrics& m = metrics[ch];
    const bool angle = ch == kChPhi || ch == kChTheta || ch == kChPsi;
    const char* unit = angle ? "rad" : "m";
    // The channel law's output: m/s² for z, x, y; N·m for the attitude torques.
    const char* effort = angle ? "N²·m²·s" : "m²/s³";
    const char* chatter = angle ? "N·m/s" : "m/s³";
    const char* kind = m.kind == ReferenceKind::step ? "step" : m.kind == ReferenceKind::regulation ? "regulation"
                                                                                                    : "tracking";
    const std::string overshoot =
        m.kind == ReferenceKind::regulation ? with_unit(m.overshoot, unit) : with_unit(m.overshoot, "%");
    std::snprintf(buf, sizeof buf, "%-8s %-10s %10s %12s %10s %12s %12s %14s %14s %12s\n",
                  std::string(kChannelNames[ch]).c_str(), kind, with_unit(m.rise_time, "s").c_str(), overshoot.c_str(),
                  with_unit(m.settling_time, "s").c_str(), with_unit(m.steady_state_error, unit).c_str(),
                  with_unit(m.rmse, unit).c_str(), with_unit(m.control_effort, effort).c_str(),
                  with_unit(m.chattering, chatter).c_str(), with_unit(m.residual_oscillation, unit).c_str());
    out += buf;
  }
  out += "overshoot: % of the step (step channels) or the peak deviation (regulated channels); effort ∫u² dt and "
         "chattering Σ|Δu| per second of the channel law's output u\n";
  return out;
}

reports::RunSignals run_signals(const ClosedLoopRecord& r, const std::string& label) {
  reports::RunSignals s;
  s.label = label;
  s.t = r.t;
  for (int c = 0; c < kChannelCount; ++c) {
    s.output[c].reserve(r.size());
    for (const auto& x : r.state) s.output[c].push_back(x(kChannelState[c]));
    s.reference[c] = r.ref[c];
    s.s[c] = r.s[c];
  }
  for (int i = 0; i < 4; ++i)
    for (const auto& u : r.inputs) s.inputs[i].push_back(u(i));
  return s;
}

void drop_last(ClosedLoopRecord* r) {
  r->t.pop_back(); r->state.pop_back(); r->inputs.pop_back(); r->speeds.pop_back(); r->command.pop_back();
  for (int c = 0; c < kChannelCount; ++c) {
    r->ref[c].pop_back(); r->err[c].pop_back(); r->s[c].pop_back(); r->s_dot[c].pop_back(); r->u[c].pop_back();
  }
}

/// Samples a plot keeps at most: a longer run is plotted every N-th step.
constexpr long kPlotSamples = 60'000;

int run_simulate(const std::string& case_path, const std::string& out_dir, bool plots, int every, int precision) {
  Case c = load_case(case_path, kMaxStreamedSteps);
  const CaseRequirements requirements = read_requirements(c);  // validated before any output
  // Requirements are evaluated over the whole run held in memory.
  if (!requirements.list.empty()) check_run_length(c.sim, c.duration_where + " (with `requirements`)");
  ensure_output_dir(out_dir);
  SigintScope sigint;
  c.sim.interrupt = &interrupt_flag();
  if (!c.closed_loop) return simulate_open_loop(c, out_dir, every, precision);
  for (const auto& w : c.closed_loop->warnings) std::cerr << "qcd: " << w << "\n";
  const long steps = c.sim.steps();
  check_disk_space(out_dir, steps, closed_loop_columns().size(), every, precision);
  // Nothing per step is kept but what the plots show (at most kPlotSamples
  // instants) and, when the case has requirements, the run they are evaluated on.
  if (steps > 100'000)
    std::fprintf(stderr, "qcd simulate: %ld steps, streamed to %s/trajectory.csv and measured in a second run; Ctrl-C "
                         "stops and keeps the trajectory so far\n", steps, out_dir.c_str());
  const long plot_every = std::max<long>(1, (steps + kPlotSamples) / kPlotSamples);
  ClosedLoopRecord plotted, whole;
  TrajectoryWriter csv(out_dir + "/trajectory.csv", closed_loop_columns(), every, precision);
  std::vector<double> row;
  long k = 0;
  bool provisional = false;  // plotted's last entry is the latest instant, not a plot sample
  const StreamedOutcome run = stream_closed_loop_case(c, [&](const ClosedLoopView<double>& v) {
    closed_loop_row(v, &row);
    csv.add(row);
    if (!requirements.list.empty()) whole.add(v);
    if (plots) {
      // The latest instant stays in the plot until the next one, so that a
      // run that diverges between plot samples is drawn up to its end.
      if (provisional) drop_last(&plotted);
      plotted.add(v);
      provisional = k % plot_every != 0;
    }
    ++k;
  });
  const bool diverged = run.result.status == SimStatus::diverged;
  const bool interrupted = run.result.interrupted;
  csv.finish(interrupted ? "interrupted by the user (SIGINT or SIGTERM) at t = " + std::to_string((k - 1) * c.sim.dt_ctrl) +
                               " s; no metrics"
                         : "");
  // A diverged or interrupted run has no metrics (SPEC §10): every value null, never a number.
  nlohmann::json summary = summary_json(run.result, metrics_json(run.metrics_valid ? run.metrics : std::array<ChannelMetrics, kChannelCount>{}));
  summary["controller"] = std::string(to_string(c.closed_loop->controller.type));
  summary["plant"] = plant_description(c.vehicle);
  nlohmann::json req;
  if (!requirements.list.empty() && !interrupted) {
    req = requirements_json(requirements.list, requirement_table(whole, closed_loop_rows(whole), requirements.envelope), run.result);
    summary["requirements"] = req;
  }
  summary["warnings"] = c.closed_loop->warnings;
  summary["trajectory_rows"] = csv.rows();
  if (every > 1) summary["trajectory_every"] = every;  // trajectory.csv keeps every N-th step
  if (precision != 17) summary["trajectory_precision"] = precision;
  if (interrupted) summary["partial"] = true;
  std::vector<std::string> notes;
  if (!plots) remove_stale_figures(out_dir + "/plots");
  if (plots && plotted.size() >= 2) {
    if (plot_every > 1) {
      notes.push_back("the plots show one control step in " + std::to_string(plot_every) + " of the " +
                      std::to_string(k) + " (the metrics use every step)");
      summary["plot_every"] = plot_every;
    }
    const auto files = reports::plot_run(run_signals(plotted, std::string(to_string(c.closed_loop->controller.type))),
                                         out_dir + "/plots", &notes);
    nlohmann::json list = nlohmann::json::array();
    for (const auto& f : files) list.push_back("plots/" + f);
    summary["plots"] = list;
  }
  write_file_atomic(out_dir + "/summary.json", summary.dump(2) + "\n");
  if (interrupted) {
    std::printf("%s (%s): PARTIAL — interrupted at t = %.6g s, no metrics; the trajectory up to then is in %s/trajectory.csv\n",
                c.name.c_str(), std::string(to_string(c.closed_loop->controller.type)).c_str(),
                (k - 1) * c.sim.dt_ctrl, out_dir.c_str());
  } else if (diverged) {
    std::printf("%s (%s): diverged at t = %.6g s (%s); no metrics (the trajectory up to then is in %s/trajectory.csv)\n",
                c.name.c_str(), std::string(to_string(c.closed_loop->controller.type)).c_str(), run.result.diverged_at,
                run.result.reason.c_str(), out_dir.c_str());
  } else {
    std::printf("%s (%s): ok, %ld steps of %.6g s%s\n", c.name.c_str(),
                std::string(to_string(c.closed_loop->controller.type)).c_str(), run.result.steps, c.sim.dt_ctrl,
                run.result.saturated ? " (rotors saturated)" : "");
    std::printf("%s", metrics_table(run.metrics).c_str());
  }
  for (const auto& q : requirements.list) {
    if (interrupted) break;
    const nlohmann::json& j = req[q.name];
    std::printf("requirement %s (%s): robustness %s, %s\n", q.name.c_str(), q.formula.text().c_str(),
                j["robustness"].is_null() ? j["robustness_text"].get<std::string>().c_str()
                                          : cell(j["robustness"].get<double>()).c_str(),
                j["satisfied"].get<bool>() ? "satisfied" : "violated");
  }
  if (const std::string note = negative_thrust_note(run.result, c.sim.dt_ctrl); !note.empty())
    std::fprintf(stderr, "qcd: %s\n", note.c_str());
  for (const auto& n : notes) std::cerr << "qcd: " << n << "\n";
  return kExitOk;
}

}  // namespace qcd::app
