#include "app/motor_lag_sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "app/closed_loop_case.hpp"
#include "app/interrupt.hpp"
#include "core/distributed.hpp"
#include "core/result_bytes.hpp"
#include "reports/gnuplot.hpp"
#include "core/timing.hpp"

namespace qcd::app {

namespace {

constexpr const char* kColors[4] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};

std::string fmt(double v) { return reports::format_number(v, 4); }
std::string fmt(const std::optional<double>& v) { return v ? fmt(*v) : std::string("—"); }
std::string ms(double seconds) { return fmt(1000.0 * seconds) + " ms"; }

nlohmann::json opt_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

bool ok(const LagSweepRun& r) { return r.done && r.result.status == SimStatus::ok; }

std::string status_text(const LagSweepRun& r) {
  if (!r.done) return "not run (interrupted)";
  if (r.result.status == SimStatus::diverged) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "diverged at %.3f s (%s)", r.result.diverged_at, r.result.reason.c_str());
    return buf;
  }
  return r.settled() ? "settles" : "does not settle";
}

}  // namespace

bool LagSweepRun::settled() const {
  if (!done || result.status != SimStatus::ok) return false;
  for (int ch : {kChX, kChY, kChZ})
    if (!metrics[ch].settling_time) return false;
  return true;
}

const LagSweepRun* LagSweep::find(const std::string& group, const std::string& controller, double motor_lag) const {
  for (const auto& r : runs)
    if (r.group == group && r.controller == controller && r.motor_lag == motor_lag) return &r;
  return nullptr;
}

std::optional<double> LagSweep::largest_settling_lag(const std::string& group, const std::string& controller) const {
  std::optional<double> best;
  for (double lag : lags) {
    const LagSweepRun* r = find(group, controller, lag);
    if (!r || !r->settled()) break;
    best = lag;
  }
  return best;
}

Case with_motor_lag(Case c, double motor_lag) {
  if (motor_lag > 0.0) c.vehicle.actuator.motor_lag = motor_lag;
  return c;
}

Case without_disturbances(Case c) {
  DisturbanceOptions& d = c.closed_loop->disturbances;
  d.aero_amplitude = 0.0;
  d.sensor_amplitude = 0.0;
  d.external_scale = 0.0;
  d.gust.enabled = false;
  d.dryden.enabled = false;
  d.measurement_sigma.fill(0.0);
  return c;
}

LagSweep run_motor_lag_sweep(const std::vector<LagSweepGroup>& groups, const std::vector<double>& lags, int threads) {
  LagSweep sweep;
  sweep.lags = lags;
  struct Job {
    const Case* c;
    LagSweepRun run;
  };
  std::vector<Job> jobs;
  for (const auto& g : groups) {
    sweep.groups.push_back(g.name);
    sweep.group_notes.push_back(g.note);
    for (const auto& [controller, c] : g.cases)
      if (std::find(sweep.controllers.begin(), sweep.controllers.end(), controller) == sweep.controllers.end())
        sweep.controllers.push_back(controller);
    for (const auto& [controller, c] : g.cases)
      for (double lag : lags) {
        Job j{&c, {}};
        j.run.group = g.name;
        j.run.controller = controller;
        j.run.motor_lag = lag;
        jobs.push_back(std::move(j));
      }
  }
  std::atomic<bool>& interrupted = interrupt_flag();
  std::mutex io;
  std::size_t finished = 0;
  const auto start = std::chrono::steady_clock::now();
  const bool alone = distributed_size() == 1;
  distributed_for(
      int(jobs.size()), threads, &interrupted,
      [&](int i) -> std::optional<std::string> {
        if (interrupted.load()) return std::nullopt;
        LagSweepRun run = jobs[std::size_t(i)].run;
        Case c = with_motor_lag(*jobs[std::size_t(i)].c, run.motor_lag);
        c.sim.interrupt = &interrupted;  // Ctrl-C inside a run, not only between runs (issue 19)
        const ClosedLoopOutcome out = run_closed_loop_case(c);
        if (out.result.interrupted) return std::nullopt;  // not run (interrupted)
        run.result = out.result;
        if (out.result.status == SimStatus::ok) run.metrics = out.metrics;
        run.done = true;
        if (alone) {
          std::lock_guard<std::mutex> lock(io);
          std::fprintf(stderr, "qcd reproduce: motor lag [%zu/%zu] %s, %s, T_m = %s: %s (%.1f s elapsed)\n", ++finished,
                       jobs.size(), run.group.c_str(), run.controller.c_str(), ms(run.motor_lag).c_str(),
                       status_text(run).c_str(), seconds_since(start));
        }
        ByteWriter w;
        put_result(w, run.result);
        put_metrics(w, run.metrics);
        return w.take();
      },
      [&](int i, const std::string& bytes) {
        LagSweepRun& run = jobs[std::size_t(i)].run;
        ByteReader r(bytes);
        get_result(r, run.result);
        get_metrics(r, run.metrics);
        run.done = true;
      },
      [&](long done) {
        if (!alone)
          std::fprintf(stderr, "qcd reproduce: motor lag [%ld/%zu] runs finished on %d ranks (%.1f s elapsed)\n", done,
                       jobs.size(), distributed_size(), seconds_since(start));
      });
  sweep.interrupted = interrupted.load();
  for (auto& j : jobs) sweep.runs.push_back(std::move(j.run));
  return sweep;
}

nlohmann::json motor_lag_json(const LagSweep& sweep) {
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : sweep.runs) {
    nlohmann::json m = nlohmann::json::object();
    for (int ch : {kChX, kChY, kChZ}) {
      const ChannelMetrics& cm = r.metrics[ch];
      const bool have = ok(r);
      m[std::string(kChannelNames[ch])] = {{"settling_time", have ? opt_json(cm.settling_time) : nullptr},
                                           {"rmse", have ? opt_json(cm.rmse) : nullptr},
                                           {"residual_oscillation", have ? opt_json(cm.residual_oscillation) : nullptr}};
    }
    runs.push_back({{"group", r.group},
                    {"controller", r.controller},
                    {"motor_lag", r.motor_lag},
                    {"status", !r.done ? "not run" : r.result.status == SimStatus::ok ? "ok" : "diverged"},
                    {"diverged_at", r.done && r.result.status == SimStatus::diverged ? nlohmann::json(r.result.diverged_at)
                                                                                     : nlohmann::json(nullptr)},
                    {"diverged_reason", r.done && r.result.status == SimStatus::diverged ? nlohmann::json(r.result.reason)
                                                                                         : nlohmann::json(nullptr)},
                    {"settled", r.settled()},
                    {"metrics", m}});
  }
  nlohmann::json largest = nlohmann::json::object();
  for (const auto& g : sweep.groups)
    for (const std::string& c : sweep.controllers) largest[g][c] = opt_json(sweep.largest_settling_lag(g, c));
  return {{"motor_lags", sweep.lags}, {"runs", runs}, {"largest_settling_motor_lag", largest},
          {"partial", sweep.interrupted}};
}

void report_motor_lag_sweep(const LagSweep& sweep, const std::filesystem::path& out_dir, bool plots,
                            reports::Document* doc, std::vector<std::string>* notes, const std::string& flown) {
  doc->heading(1, "With a motor lag");
  doc->paragraph(
      "The seed's plant has no actuator dynamics: the tables above apply each rotor's thrust as commanded and lag only "
      "the rotor speeds that enter Omega-bar (SPEC section 2, the speed lag of 20 ms). A physical vehicle's thrust "
      "follows its command through a motor lag T_m (20-80 ms on real vehicles, about 60-70 ms on a Crazyflie). Here "
      "the same cases, " + flown + ", fly with T_m = 0 (the seed's plant) up to 50 ms. Residual oscillation "
      "is the peak-to-peak tracking error over the last 3 s of the run; the 2 % band of the 1 m step is 0.02 m wide "
      "on either side. A run settles when x, y and z are inside their 2 % band from some time to the end." +
      std::string(sweep.interrupted ? " INTERRUPTED: runs marked 'not run' are missing." : ""));
  for (std::size_t gi = 0; gi < sweep.groups.size(); ++gi) {
    const std::string& g = sweep.groups[gi];
    doc->heading(2, g);
    doc->paragraph(sweep.group_notes[gi]);
    std::vector<std::vector<std::string>> rows;
    for (const std::string& c : sweep.controllers)
      for (double lag : sweep.lags) {
        const LagSweepRun* r = sweep.find(g, c, lag);
        if (!r) continue;
        std::vector<std::string> row{c, lag == 0.0 ? "0 (seed's plant)" : ms(lag), status_text(*r)};
        for (int ch : {kChX, kChY, kChZ}) row.push_back(ok(*r) ? fmt(r->metrics[ch].residual_oscillation) : "—");
        for (int ch : {kChX, kChY, kChZ}) row.push_back(ok(*r) ? fmt(r->metrics[ch].settling_time) : "—");
        for (int ch : {kChX, kChY, kChZ}) row.push_back(ok(*r) ? fmt(r->metrics[ch].rmse) : "—");
        rows.push_back(row);
      }
    doc->table({"controller", "T_m", "outcome", "resid. x (m)", "resid. y (m)", "resid. z (m)", "settle x (s)",
                "settle y (s)", "settle z (s)", "RMSE x (m)", "RMSE y (m)", "RMSE z (m)"},
               rows);
    std::vector<std::string> largest;
    for (const std::string& c : sweep.controllers) {
      const auto l = sweep.largest_settling_lag(g, c);
      if (!sweep.find(g, c, 0.0)) continue;  // not flown in this group
      largest.push_back(c + ": " +
                        (l ? "settles for every T_m up to " + ms(*l) : std::string("does not settle even at T_m = 0")));
    }
    doc->paragraph("Largest motor lag of the grid up to which each controller settles in x, y and z:");
    doc->bullets(largest);
    if (!plots) continue;
    reports::Plot p;
    p.title = g + ": x and y residual oscillation against the motor lag";
    p.xlabel = "motor lag T_m (ms)";
    p.ylabel = "peak-to-peak error over the last 3 s (m)";
    p.logy = true;
    for (std::size_t k = 0; k < sweep.controllers.size(); ++k)
      for (int ch : {kChX, kChY}) {
        reports::Series s;
        s.title = sweep.controllers[k] + " " + std::string(kChannelNames[ch]);
        s.style = ch == kChX ? "linespoints" : "points";
        s.color = kColors[k % 4];
        for (double lag : sweep.lags) {
          const LagSweepRun* r = sweep.find(g, sweep.controllers[k], lag);
          if (!r || !ok(*r) || !r->metrics[ch].residual_oscillation) continue;
          s.x.push_back(1000.0 * lag);
          s.y.push_back(std::max(*r->metrics[ch].residual_oscillation, 1e-6));
        }
        if (!s.x.empty()) p.series.push_back(s);
      }
    reports::Series lost;  // the runs that flew away have no residual: marked at the top
    lost.title = "diverged (no metrics)";
    lost.style = "points";
    lost.color = "#000000";
    for (const std::string& c : sweep.controllers)
      for (double lag : sweep.lags)
        if (const LagSweepRun* r = sweep.find(g, c, lag); r && r->done && r->result.status == SimStatus::diverged) {
          lost.x.push_back(1000.0 * lag);
          lost.y.push_back(2.0);
        }
    if (!lost.x.empty()) p.series.push_back(lost);
    reports::Series band;
    band.title = "0.02 m (2 % of the 1 m step)";
    band.color = "#7f7f7f";
    band.x = {0.0, 1000.0 * sweep.lags.back()};
    band.y = {0.02, 0.02};
    p.series.push_back(band);
    std::filesystem::create_directories(out_dir / "figures");
    std::string slug;
    for (char ch : g) slug += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
    const std::string file = "figures/motor_lag_" + slug + ".svg";
    std::string err;
    if (reports::render_svg(p, (out_dir / file).string(), &err))
      doc->image(file, p.title);
    else if (notes)
      notes->push_back(file + ": " + err);
  }
}

}  // namespace qcd::app
