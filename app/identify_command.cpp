// `qcd identify CASE.yaml --data LOG.csv --out DIR` (issue 6): parameter
// identification from a flight log; writes DIR/identification.json (SPEC §10),
// DIR/report.md, DIR/index.html with plots, DIR/fit.csv and DIR/vehicle.yaml.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/interrupt.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/identify_case.hpp"
#include "app/vehicle_file.hpp"
#include "app/yaml_reader.hpp"
#include "design/identify.hpp"
#include "verify/certify.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string fmt(double v, const char* f = "%.6g") {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

nlohmann::json identification_json(const IdentifyCase& c, const design::IdentificationSummary& s,
                                   const std::vector<std::string>& data_paths,
                                   const std::vector<design::ValidationResult>& validation) {
  nlohmann::json j;
  // SPEC §10 fields.
  nlohmann::json params = nlohmann::json::object();
  for (const auto& e : s.parameters) {
    nlohmann::json p;
    p["value"] = e.value;
    p["std"] = e.identifiable ? number_or_null(e.std) : nlohmann::json(nullptr);
    p["ci95"] = e.identifiable && std::isfinite(e.std) ? nlohmann::json::array({e.ci_low, e.ci_high})
                                                       : nlohmann::json(nullptr);
    p["identifiable"] = e.identifiable;
    p["held"] = e.held;
    if (s.bootstrap_replicates > 0) {
      p["bootstrap_std"] = number_or_null(e.boot_std);
      p["bootstrap_ci95"] = std::isfinite(e.boot_low) ? nlohmann::json::array({e.boot_low, e.boot_high})
                                                       : nlohmann::json(nullptr);
    }
    params[e.name] = p;
  }
  j["parameters"] = params;
  j["rms_residual"] = s.rms_residual;
  j["segments"] = s.segments.size();
  j["seconds"] = s.seconds;
  // Further detail (readers of the SPEC fields may ignore it).
  j["status"] = s.partial ? "interrupted" : (s.converged ? "converged" : "not_converged");
  j["partial"] = s.partial;
  j["termination"] = s.termination;
  j["message"] = s.message;
  j["linear_solver"] = s.linear_solver;
  j["iterations"] = s.iterations;
  j["initial_cost"] = s.initial_cost;
  j["final_cost"] = s.final_cost;
  j["residual_variance"] = s.residual_variance;
  j["covariance"] = s.covariance_message;
  j["ci95_method"] = "Gauss-Newton: value +- 1.96 std from the covariance above";
  if (s.bootstrap_replicates > 0) {
    j["bootstrap"] = {{"method", s.bootstrap_message},
                      {"replicates", s.bootstrap_replicates},
                      {"blocks", s.bootstrap_blocks},
                      {"segments_per_block", s.bootstrap_block_segments},
                      {"seconds", s.bootstrap_seconds}};
  }
  j["case"] = c.path;
  j["data"] = data_paths.size() == 1 ? nlohmann::json(data_paths[0]) : nlohmann::json(data_paths);
  nlohmann::json windows = nlohmann::json::array();
  for (std::size_t w = 0; w < s.windows.size(); ++w) {
    nlohmann::json x = nlohmann::json::array({s.windows[w].first, s.windows[w].second});
    windows.push_back(x);
  }
  j["windows"] = windows;
  if (s.log_names.size() > 1 || !c.logs.empty()) {
    nlohmann::json logs = nlohmann::json::array();
    for (std::size_t l = 0; l < s.log_names.size(); ++l) {
      nlohmann::json w = nlohmann::json::array();
      for (std::size_t k = 0; k < s.windows.size(); ++k)
        if (s.log_of_window[k] == int(l)) w.push_back({s.windows[k].first, s.windows[k].second});
      const auto& t = s.fitted_terms_of_log[l];
      logs.push_back({{"name", s.log_names[l]},
                      {"file", data_paths[l]},
                      {"windows", w},
                      {"model_terms",
                       {{"torque_bias", {t.torque_bias(0), t.torque_bias(1), t.torque_bias(2)}}, {"delay", t.delay},
                        {"thrust_scale", t.thrust_scale}}}});
    }
    j["logs"] = logs;
  }
  nlohmann::json un = nlohmann::json::array();
  for (const auto& u : s.unidentifiable) {
    nlohmann::json x;
    x["parameters"] = u.names;
    x["null_direction_log"] = u.null_direction;
    x["reason"] = u.reason;
    x["combination"] = u.combination.empty() ? nlohmann::json(nullptr) : nlohmann::json(u.combination);
    x["value"] = number_or_null(u.value);
    x["std"] = number_or_null(u.std);
    un.push_back(x);
  }
  j["unidentifiable"] = un;
  nlohmann::json sig = nlohmann::json::object();
  for (const auto& st : s.signals)
    sig[st.name] = {{"unit", st.unit}, {"noise_sigma", st.sigma}, {"rms", st.rms}, {"rms_initial", st.rms_initial},
                    {"mean", st.mean}, {"samples", st.samples}};
  j["signals"] = sig;
  j["hover_command"] = number_or_null(design::hover_command(s.fitted));
  j["model_terms"] = {{"torque_bias", {s.fitted_terms.torque_bias(0), s.fitted_terms.torque_bias(1), s.fitted_terms.torque_bias(2)}},
                      {"delay", s.fitted_terms.delay},
                      {"thrust_scale", s.fitted_terms.thrust_scale}};
  j["noise_method"] = s.noise_method;
  j["warnings"] = s.warnings;
  nlohmann::json ex = nlohmann::json::array();
  for (const auto& e : s.excitation) {
    const auto v3 = [](const Vec3<double>& v) {
      return nlohmann::json::array({number_or_null(v(0)), number_or_null(v(1)), number_or_null(v(2))});
    };
    ex.push_back({{"log", e.log}, {"samples", e.samples}, {"rate_rms", v3(e.rate_rms)},
                  {"rotor_torque_spread", v3(e.torque_spread)}, {"unexplained_torque_spread", v3(e.unexplained_spread)},
                  {"unexplained_to_rotor_ratio", v3(e.ratio)}, {"correlation", v3(e.correlation)}});
  }
  j["excitation"] = ex;
  nlohmann::json share = nlohmann::json::object();
  for (std::size_t i = 0; i < s.information_share.size() && i < s.parameters.size(); ++i)
    share[s.parameters[i].name] = s.information_share[i];
  j["information_share_by_window"] = share;
  // A fitted vehicle the other commands would reject is said as such.
  std::string vehicle_problem;
  if (!is_valid(s.fitted, &vehicle_problem)) j["vehicle_problem"] = vehicle_problem;
  if (!validation.empty()) {
    nlohmann::json v = nlohmann::json::array();
    for (const auto& r : validation) v.push_back(validation_json(r));
    j["validation"] = v;
  }
  return j;
}

namespace {

/// vehicle.yaml (SPEC §14): the fitted vehicle by value and, where the fit
/// gives a 95 % interval for a parameter certify boxes over, the
/// `uncertainty:` box that certify and design read as P.
std::string vehicle_yaml(const design::IdentificationSummary& s, const std::string& source) {
  const auto x = [](double v) { return exact_text(v); };
  std::ostringstream y;
  if (s.partial)
    y << "# PARTIAL (interrupted): the best iterate when the identification was stopped, not a converged fit.\n";
  y << "# Vehicle identified by `qcd identify`; a case loads it with `vehicle: path/to/vehicle.yaml` (or pastes\n"
       "# the mapping below under `vehicle:`).\n";
  QuadParams p = s.fitted;
  p.name += "_identified";
  p.source = source;
  p.actuator.kind = ActuatorKind::command;  // the identification model's actuator: the logged command
  y << "vehicle:\n" << vehicle_mapping_yaml(p, "  ");
  std::ostringstream box, held;
  for (const design::ParameterEstimate& e : s.parameters) {
    const bool boxable = verify::param_index(e.name) >= 0;
    if (boxable && e.identifiable && std::isfinite(e.ci_low) && std::isfinite(e.ci_high) && e.ci_low < e.ci_high)
      box << "  " << e.name << ": [" << x(e.ci_low) << ", " << x(e.ci_high) << "]\n";
    else
      held << (held.tellp() > 0 ? ", " : "") << e.name;
  }
  if (box.tellp() > 0)
    y << "# The 95 % intervals of the identification (identification.json ci95) of the parameters certify boxes\n"
         "# over: certify and design read them as P where their case has no certify.parameters.\n"
      << "uncertainty:\n" << box.str();
  if (held.tellp() > 0) y << "# Not in the box (no interval, or not a certify parameter): " << held.str() << "\n";
  const design::ModelTerms& terms = s.fitted_terms;
  y << "# Identification-model terms that are not vehicle parameters (identification.json, model_terms):\n";
  y << "#   torque_bias: [" << x(terms.torque_bias(0)) << ", " << x(terms.torque_bias(1)) << ", " << x(terms.torque_bias(2))
    << "] N m (constant body torque)\n";
  y << "#   delay: " << x(terms.delay) << " s (logged command to motor lag)\n";
  return y.str();
}

struct PlotFile {
  std::string file, caption;
};

/// Measured vs predicted plots, one set per window (gnuplot SVG via reports/).
std::vector<PlotFile> make_plots(const design::IdentificationSummary& s, const std::string& dir,
                                 std::vector<std::string>* notes) {
  std::vector<PlotFile> out;
  if (!reports::gnuplot_available()) {
    notes->push_back("gnuplot not found: plots skipped");
    return out;
  }
  const int nwin = std::max<int>(1, int(s.windows.size()));
  const char* names[4] = {"gyro_x", "gyro_y", "gyro_z", "specific_force_z"};
  const char* labels[4] = {"p (rad/s)", "q (rad/s)", "r (rad/s)", "specific force z (m/s^2)"};
  for (int w = 0; w < nwin; ++w) {
    for (int sig = 0; sig < 4; ++sig) {
      reports::Plot plot;
      plot.title = std::string(names[sig]) + ": measured vs predicted, window " + std::to_string(w + 1);
      if (s.log_names.size() > 1) plot.title += " (" + s.log_names[std::size_t(s.log_of_window[std::size_t(w)])] + ")";
      plot.xlabel = "t (s)";
      plot.ylabel = labels[sig];
      reports::Series meas, pred;
      meas.title = "measured";
      meas.color = "#999999";
      pred.title = "predicted (multiple shooting)";
      pred.color = "#d62728";
      for (std::size_t k = 0; k < s.t.size(); ++k) {
        if (s.window_of_sample[k] != w) continue;
        meas.x.push_back(s.t[k]);
        meas.y.push_back(s.measured[k](sig));
        pred.x.push_back(s.t[k]);
        pred.y.push_back(s.predicted[k](sig));
      }
      if (meas.x.empty()) continue;
      // Beside the whole window, its 2 s around the largest measured
      // excursion from the window's mean, every sample (issue 35): the fit's
      // phase and amplitude show there, not at the whole window's scale.
      double mean = 0.0;
      for (double v : meas.y) mean += v / double(meas.y.size());
      std::size_t peak = 0;
      for (std::size_t k = 0; k < meas.y.size(); ++k)
        if (std::abs(meas.y[k] - mean) > std::abs(meas.y[peak] - mean)) peak = k;
      const double span = meas.x.back() - meas.x.front();
      const double z0 = span <= 2.0 ? meas.x.front()
                                    : std::clamp(meas.x[peak] - 1.0, meas.x.front(), meas.x.back() - 2.0);
      reports::Plot zoom = plot;
      zoom.title = std::string(names[sig]) + ": 2 s zoom, window " + std::to_string(w + 1);
      zoom.series = {meas, pred};
      for (reports::Series& z : zoom.series) {
        reports::Series kept = z;
        kept.x.clear();
        kept.y.clear();
        for (std::size_t k = 0; k < z.x.size(); ++k)
          if (z.x[k] >= z0 && z.x[k] <= z0 + 2.0) {
            kept.x.push_back(z.x[k]);
            kept.y.push_back(z.y[k]);
          }
        z = kept;
      }
      plot.series = {reports::decimate(meas, 6000), reports::decimate(pred, 6000)};
      const std::string file = std::string(names[sig]) + "_w" + std::to_string(w + 1) + ".svg";
      const std::string zoom_file = std::string(names[sig]) + "_w" + std::to_string(w + 1) + "_zoom.svg";
      std::string err;
      if (reports::render_svg(plot, dir + "/" + file, &err)) {
        out.push_back({file, plot.title + " (the whole window)"});
      } else {
        notes->push_back("plot " + file + " failed: " + err);
      }
      if (reports::render_svg(zoom, dir + "/" + zoom_file, &err)) {
        out.push_back({zoom_file, zoom.title + ": t = " + fmt(z0, "%.2f") + " to " + fmt(z0 + 2.0, "%.2f") +
                                      " s, around the largest measured excursion; measured grey, predicted red"});
      } else {
        notes->push_back("plot " + zoom_file + " failed: " + err);
      }
    }
  }
  return out;
}

/// The published Crazyflie 2.0 thrust curve per motor against the 16-bit PWM
/// command: J. Förster, "System Identification of the Crazyflie 2.0 Nano
/// Quadrocopter", BSc thesis, ETH Zürich, 2015, f = a·cmd² + b·cmd + c (N).
constexpr double kForster2015A = 2.130295e-11, kForster2015B = 1.032633e-6, kForster2015C = 5.484560e-4;

/// The identified per-motor thrust curve against Förster 2015's (issue 35),
/// both over the 16-bit PWM command (cmd = u · the case's motor full scale).
std::vector<PlotFile> thrust_curve_plot(const IdentifyCase& c, const design::IdentificationSummary& s,
                                        const std::string& dir, std::vector<std::string>* notes) {
  std::vector<PlotFile> out;
  if (!reports::gnuplot_available()) return out;
  const double full = c.columns.motor_full_scale;
  reports::Plot plot;
  plot.title = "thrust per motor against the PWM command";
  plot.xlabel = "motor command cmd (16-bit PWM)";
  plot.ylabel = "thrust per motor f (N)";
  reports::Series fit, forster;
  fit.title = "this fit: c0 + c1 u + c2 u^2, u = cmd/" + fmt(full, "%.0f");
  fit.color = "#d62728";
  forster.title = "Förster 2015 (published)";
  forster.color = "#000000";
  forster.style = "lines dashtype 2";
  const auto& a = s.fitted.actuator;
  for (int k = 0; k <= 200; ++k) {
    const double cmd = 65535.0 * k / 200.0, u = cmd / full;
    fit.x.push_back(cmd);
    fit.y.push_back(a.c0 + a.c1 * u + a.c2 * u * u);
    forster.x.push_back(cmd);
    forster.y.push_back(kForster2015A * cmd * cmd + kForster2015B * cmd + kForster2015C);
  }
  plot.series = {fit, forster};
  std::string err;
  if (reports::render_svg(plot, dir + "/thrust_curve.svg", &err))
    out.push_back({"thrust_curve.svg", "Per-motor thrust (N) of the identified curve (red) against the published "
                                       "Crazyflie 2.0 curve of Förster 2015 (black, dashed) over the 16-bit PWM command"});
  else
    notes->push_back("plot thrust_curve.svg failed: " + err);
  return out;
}

reports::Document make_report(const IdentifyCase& c, const design::IdentificationSummary& s, const design::FlightLog& log,
                              const std::string& data_text, const std::vector<PlotFile>& plots,
                              const std::vector<design::ValidationResult>& validation,
                              const std::vector<PlotFile>& validation_plots, const std::vector<std::string>& notes,
                              const std::vector<PlotFile>& curve_plots) {
  using reports::Document;
  Document d("Identification: " + c.name);
  {
    // Verdict first (issue 19): which parameters the log fixes, and how the solve ended.
    std::size_t free = 0, identified = 0;
    std::string not_identified;
    for (const auto& e : s.parameters) {
      if (e.held) continue;
      ++free;
      if (e.identifiable && std::isfinite(e.std)) ++identified;
      else not_identified += (not_identified.empty() ? "" : ", ") + e.name;
    }
    std::string v = s.partial ? "Verdict (PARTIAL: interrupted, the best iterate so far): " : "Verdict: ";
    v += std::to_string(identified) + " of " + std::to_string(free) + " free parameters identified with 95 % intervals";
    if (!not_identified.empty()) v += "; NOT identified by these data: " + not_identified;
    v += "; RMS whitened residual " + fmt(s.rms_residual, "%.3g") + " (1 is a fit to the noise model); Ceres " +
         (s.converged ? std::string("converged") : "did NOT converge (" + s.termination + ")") + ".";
    d.paragraph(v);
  }
  if (!s.warnings.empty()) {
    std::vector<std::string> w;
    for (const auto& x : s.warnings) w.push_back("WARNING: " + x);
    d.bullets(w);
  }
  d.paragraph(c.description);
  d.bullets({"case: " + c.path,
             "plant (SPEC section 2): the rigid-body model with `command` rotors whose normalised command passes the "
             "motor lag T_m (thrust lagged, Omega-bar from the lagged speeds); T_m is a fitted or held parameter",
             "data: " + data_text,
             "segments: " + std::to_string(s.segments.size()) + " of about " + fmt(c.options.segment_length) +
                 " s, cut at steps > " + fmt(c.options.gap_factor) + " x median step (" + fmt(s.median_step * 1e3) +
                 " ms) and where all motors are off",
             "solver: Levenberg-Marquardt, linear solver " + s.linear_solver + ", " + std::to_string(s.iterations) +
                 " iterations, termination " + s.termination + (s.partial ? " (INTERRUPTED: best iterate so far)" : ""),
             "cost " + fmt(s.initial_cost) + " -> " + fmt(s.final_cost) + ", residual variance s^2 = " +
                 fmt(s.residual_variance) + ", RMS whitened residual " + fmt(s.rms_residual),
             "wall time " + fmt(s.seconds, "%.3f") + " s (Ceres " + fmt(s.solver_seconds, "%.3f") + " s, covariance " +
                 fmt(s.covariance_seconds, "%.3f") + " s)",
             "uncertainty: the 'std' and '95% CI' columns are Gauss-Newton (" + s.covariance_message +
                 ", value +- 1.96 std)" +
                 (s.bootstrap_replicates > 0 ? "; the 'bootstrap' columns are a " + s.bootstrap_message +
                                                   " (they see correlated residuals and process noise, which the "
                                                   "Gauss-Newton intervals assume away)"
                                             : std::string("; no bootstrap (identification.bootstrap)"))});
  d.heading(1, "Parameters");
  std::vector<std::vector<std::string>> rows;
  const bool boot = s.bootstrap_replicates > 0;
  for (const auto& e : s.parameters) {
    std::vector<std::string> row{e.name, fmt(e.initial), fmt(e.equation_error), fmt(e.value),
                                 e.identifiable ? fmt(e.std, "%.3g") : "—",
                                 e.identifiable && std::isfinite(e.std) ? "[" + fmt(e.ci_low) + ", " + fmt(e.ci_high) + "]" : "—"};
    if (boot) {
      row.push_back(std::isfinite(e.boot_std) ? fmt(e.boot_std, "%.3g") : "—");
      row.push_back(std::isfinite(e.boot_low) ? "[" + fmt(e.boot_low) + ", " + fmt(e.boot_high) + "]" : "—");
    }
    row.push_back(std::string(e.identifiable ? "yes" : "NO") + (e.at_bound ? " (at bound)" : "") +
                  (e.held ? " (held at its start value)" : ""));
    rows.push_back(row);
  }
  std::vector<std::string> head{"parameter", "start", "equation error", "output error", "std (GN)", "95% CI (GN)"};
  if (boot) {
    head.push_back("std (bootstrap)");
    head.push_back("95% CI (bootstrap)");
  }
  head.push_back("identifiable");
  d.table(head, rows);
  if (!s.unidentifiable.empty()) {
    d.heading(2, "Not separable by these data");
    std::vector<std::string> items;
    for (const auto& u : s.unidentifiable) {
      std::string item = u.reason;
      if (!u.combination.empty())
        item += "; the data determine " + u.combination + " = " + fmt(u.value) + " +- " + fmt(u.std, "%.3g");
      items.push_back(item);
    }
    d.bullets(items);
  }
  d.heading(1, "Excitation");
  d.paragraph("Per log and body axis: RMS body rate, the spread (1.4826 MAD) of the rotor torque the fitted model "
              "applies and of the torque it does not explain (J dw/dt + w x Jw - Jr w x Omega - tau, dw/dt by local "
              "regression over +-20 samples), their ratio and correlation. A ratio above " +
              fmt(c.options.weak_excitation_ratio, "%.2f") +
              " marks an axis the log excites weakly: unmeasured torques rival the commanded ones, and under "
              "closed-loop flight the controller's opposition to them biases the inertias. Below: the share of each "
              "parameter's information (diagonal of the reduced information) each fitted window gives.");
  {
    std::vector<std::vector<std::string>> er;
    const char* ax[3] = {"x (roll)", "y (pitch)", "z (yaw)"};
    for (const auto& e : s.excitation)
      for (int a = 0; a < 3; ++a)
        er.push_back({e.log.empty() ? "log" : e.log, ax[a], fmt(e.rate_rms(a), "%.3g"), fmt(e.torque_spread(a), "%.3g"),
                      fmt(e.unexplained_spread(a), "%.3g"), fmt(e.ratio(a), "%.2f") + (e.ratio(a) > c.options.weak_excitation_ratio ? " (weak)" : ""),
                      fmt(e.correlation(a), "%.2f")});
    d.table({"log", "axis", "RMS rate (rad/s)", "rotor torque spread (N m)", "unexplained spread (N m)", "ratio",
             "correlation"},
            er);
    std::vector<std::vector<std::string>> ir;
    std::vector<std::string> head{"parameter"};
    for (std::size_t w = 0; w < s.windows.size(); ++w)
      head.push_back((s.log_names.size() > 1 ? s.log_names[std::size_t(s.log_of_window[w])] + " " : std::string()) + "[" +
                     fmt(s.windows[w].first, "%.4g") + ", " + fmt(s.windows[w].second, "%.4g") + "] s");
    for (std::size_t i = 0; i < s.information_share.size(); ++i) {
      std::vector<std::string> row{s.parameters[i].name};
      for (double v : s.information_share[i]) row.push_back(fmt(100.0 * v, "%.1f") + " %");
      ir.push_back(row);
    }
    if (!ir.empty()) d.table(head, ir);
  }
  d.heading(1, "Residuals per signal");
  std::vector<std::vector<std::string>> sr;
  for (const auto& st : s.signals)
    sr.push_back({st.name, st.unit, fmt(st.sigma, "%.4g"), fmt(st.rms_initial, "%.4g"), fmt(st.rms, "%.4g"),
                  fmt(st.mean, "%.3g"), std::to_string(st.samples)});
  d.table({"signal", "unit", "noise sigma (whitening)", "RMS at start", "RMS fitted", "mean", "samples"}, sr);

  d.heading(1, "Thrust curve against the literature");
  d.paragraph("Per-rotor thrust f = c0 + c1 u + c2 u^2 (N) against the normalised command u. The hover command solves "
              "4 f(u) = m g; the RMS column is the specific-force residual of each static curve on the lagged logged "
              "commands (fitted T_m) over the fitted segments.");
  const auto range = design::hover_command_range(log, s.segments, s.fitted.g);
  std::vector<std::vector<std::string>> cr;
  auto curve_row = [&](const std::string& name, double c0, double c1, double c2) {
    QuadParams p = s.fitted;
    p.actuator.c0 = c0;
    p.actuator.c1 = c1;
    p.actuator.c2 = c2;
    cr.push_back({name, fmt(c0, "%.4g"), fmt(c1, "%.4g"), fmt(c2, "%.4g"), fmt(design::hover_command(p), "%.4f"),
                  fmt(c0 + 0.5 * c1 + 0.25 * c2, "%.4f"), fmt(c0 + c1 + c2, "%.4f"),
                  fmt(design::thrust_curve_rms(log, s.segments, p, c.options.gap_factor, s.fitted_terms.delay), "%.4g")});
  };
  curve_row("this fit", s.fitted.actuator.c0, s.fitted.actuator.c1, s.fitted.actuator.c2);
  curve_row("case start", c.options.vehicle.actuator.c0, c.options.vehicle.actuator.c1, c.options.vehicle.actuator.c2);
  for (const auto& rc : c.reference_curves) curve_row(rc.name, rc.c0, rc.c1, rc.c2);
  d.table({"curve", "c0", "c1", "c2", "hover u", "f(0.5) N", "f(1) N", "RMS sf (m/s^2)"}, cr);
  for (const auto& p : curve_plots) d.image(p.file, p.caption);
  d.paragraph("Mean motor command while the log hovers (|a_z - g| < 1 m/s^2, |omega| < 0.5 rad/s), 5th to 95th "
              "percentile: [" + fmt(range.first, "%.4f") + ", " + fmt(range.second, "%.4f") + "].");

  d.heading(1, "Rigid-body and motor parameters against the case's vehicle");
  d.paragraph("The case's vehicle values (for the crazyflie2 preset: Foerster 2015 inertias, the Bitcraze firmware "
              "thrustToTorque) next to the fit. Vehicle source: " + c.options.vehicle.source);
  {
    std::vector<std::vector<std::string>> vr;
    for (const auto& e : s.parameters) {
      const double ref = design::get_param(c.options.vehicle, c.options.terms, e.id);
      vr.push_back({e.name, fmt(ref), fmt(e.value), ref != 0.0 ? fmt(e.value / ref, "%.3f") : "—",
                    e.identifiable && std::isfinite(e.std) ? fmt(e.std, "%.3g") : "—"});
    }
    d.table({"parameter", "case vehicle", "fitted", "fitted / vehicle", "std"}, vr);
    const double w = s.fitted.m * s.fitted.g;
    d.paragraph("Model terms: constant body torque [" + fmt(s.fitted_terms.torque_bias(0), "%.3g") + ", " +
                fmt(s.fitted_terms.torque_bias(1), "%.3g") + ", " + fmt(s.fitted_terms.torque_bias(2), "%.3g") +
                "] N m (as a centre-of-mass offset at hover thrust: x = tau_by/(m g) = " +
                fmt(1e3 * s.fitted_terms.torque_bias(1) / w, "%.3g") + " mm, y = -tau_bx/(m g) = " +
                fmt(-1e3 * s.fitted_terms.torque_bias(0) / w, "%.3g") + " mm); command delay " +
                fmt(1e3 * s.fitted_terms.delay, "%.4g") + " ms. Whitening levels: " + s.noise_method + ".");
  }

  if (!validation.empty()) {
    d.heading(1, "Prediction on data not fitted");
    d.paragraph("Open-loop prediction over short horizons of held-out data: each horizon starts from the measured body "
                "rates (and the set's own lagged commands) and is integrated over the logged commands; 'hold' keeps "
                "each horizon's first sample. RMS over every sample after a horizon's first. The reference set is "
                "flown without the fitted torque bias and delay; the fitted set with the fitted shared terms and, on "
                "a fitted log's held-out windows, that log's own.");
    std::vector<std::vector<std::string>> vr;
    for (const auto& v : validation)
      for (const auto& e : v.errors)
        vr.push_back({v.name, std::to_string(v.horizons) + " x " + fmt(1e3 * v.horizon, "%.0f") + " ms", e.name,
                      fmt(e.rms(0), "%.4g"), fmt(e.rms(1), "%.4g"), fmt(e.rms(2), "%.4g"), fmt(e.rms(3), "%.4g")});
    d.table({"data", "horizons", "set", "RMS p (rad/s)", "RMS q (rad/s)", "RMS r (rad/s)", "RMS sf z (m/s^2)"}, vr);
    for (const auto& p : validation_plots) d.image(p.file, p.caption);
  }
  if (!plots.empty()) {
    d.heading(1, "Measured and predicted signals");
    for (const auto& p : plots) d.image(p.file, p.caption);
  }
  if (!notes.empty()) {
    d.heading(1, "Notes");
    d.bullets(notes);
  }
  d.heading(1, "Outputs");
  // Only the files the command writes (issue 35): no vehicle.yaml for a fitted vehicle that is not physical.
  std::string unphysical;
  std::vector<std::string> outputs = {"identification.json (SPEC section 10)"};
  if (is_valid(s.fitted, &unphysical))
    outputs.push_back("vehicle.yaml: the fitted vehicle, `vehicle:` mapping for case files");
  outputs.push_back("fit.csv: per used sample, measured and predicted gyro and specific force");
  d.bullets(outputs);
  return d;
}

}  // namespace

namespace {

/// Predicted vs measured body rates of a validation run: its first second, the axis it excites most.
std::vector<PlotFile> validation_plots(const std::vector<design::ValidationResult>& results, const std::string& dir,
                                       std::vector<std::string>* notes) {
  std::vector<PlotFile> out;
  if (!reports::gnuplot_available()) return out;
  const char* axis_name[3] = {"p", "q", "r"};
  for (std::size_t v = 0; v < results.size(); ++v) {
    const auto& r = results[v];
    if (r.t.empty()) continue;
    int axis = 0;
    Vec3<double> ms = Vec3<double>::Zero();
    for (const auto& y : r.measured) ms += y.head<3>().cwiseAbs2();
    ms.maxCoeff(&axis);
    reports::Plot plot;
    plot.title = r.name + ": " + axis_name[axis] + " measured vs predicted over " + fmt(1e3 * r.horizon, "%.0f") +
                 " ms horizons (first second)";
    plot.xlabel = "t (s)";
    plot.ylabel = std::string(axis_name[axis]) + " (rad/s)";
    const char* colors[] = {"#999999", "#2ca02c", "#d62728", "#1f77b4", "#9467bd"};
    std::vector<reports::Series> series(r.errors.size() + 1);
    series[0].title = "measured";
    series[0].color = colors[0];
    for (std::size_t e = 0; e < r.errors.size(); ++e) {
      series[e + 1].title = r.errors[e].name;
      series[e + 1].color = colors[(e + 1) % 5];
    }
    for (std::size_t k = 0; k < r.t.size() && r.t[k] <= r.t.front() + 1.0; ++k) {
      series[0].x.push_back(r.t[k]);
      series[0].y.push_back(r.measured[k](axis));
      for (std::size_t e = 0; e < r.errors.size(); ++e) {
        series[e + 1].x.push_back(r.t[k]);
        series[e + 1].y.push_back(r.predicted[e][k](axis));
      }
    }
    plot.series = series;
    const std::string file = "validation_" + std::to_string(v + 1) + ".svg";
    std::string err;
    if (reports::render_svg(plot, dir + "/" + file, &err)) out.push_back({file, plot.title});
    else notes->push_back("plot " + file + " failed: " + err);
  }
  return out;
}


}  // namespace

void add_case_warnings(const IdentifyCase& c, design::IdentificationSummary* s) {
  bool lag_free = false;
  for (const auto& f : c.options.free) lag_free = lag_free || f.id == design::IdentParam::T_m;
  if (!lag_free && !c.motor_lag_given)
    s->warnings.insert(s->warnings.begin(),
                       "T_m is held at " + exact_text(c.options.vehicle.actuator.motor_lag) +
                           " s, the vehicle preset's guess (the case sets no vehicle.actuator.motor_lag): the motor lag "
                           "dominates the rate response to the commands, so every other estimate absorbs its error; "
                           "free it (identification.free: T_m) or give the measured value");
}

std::vector<design::ValidationResult> validate_fit(const IdentifyCase& c, const design::IdentificationSummary& s,
                                                   const std::vector<ValidationSpec>& validation,
                                                   const std::map<std::string, design::FlightLog>& logs) {
  // Prediction on held-out data: the fitted set (its shared terms; a fitted
  // log's own terms on that log's held-out windows), the reference, hold.
  std::vector<design::ValidationResult> results;
  for (const auto& v : validation) {
    std::vector<design::PredictionSet> sets;
    design::ModelTerms terms = c.options.terms;
    if (v.fitted_log >= 0) {
      terms = s.fitted_terms_of_log[std::size_t(v.fitted_log)];
    } else {
      for (const auto& e : s.parameters)
        if (design::is_model_term(e.id) && e.name == param_name(e.id)) {
          QuadParams unused = s.fitted;
          design::set_param(&unused, &terms, e.id, e.value);
        }
    }
    sets.push_back({"fitted", s.fitted, terms});
    if (!c.reference_name.empty()) sets.push_back({c.reference_name, c.reference_vehicle, design::ModelTerms()});
    design::ValidationResult r =
        design::validate_prediction(logs.at(v.file), v.windows, c.validation_horizon, sets, c.options.gap_factor);
    r.name = v.name + (v.windows.empty() ? std::string() : " (held-out windows)");
    results.push_back(std::move(r));
  }
  return results;
}

nlohmann::json validation_json(const design::ValidationResult& v) {
  nlohmann::json sets = nlohmann::json::object();
  for (const auto& e : v.errors)
    sets[e.name] = {{"gyro_x", number_or_null(e.rms(0))}, {"gyro_y", number_or_null(e.rms(1))},
                    {"gyro_z", number_or_null(e.rms(2))}, {"specific_force_z", number_or_null(e.rms(3))}};
  return {{"name", v.name}, {"horizon", v.horizon}, {"horizons", v.horizons}, {"samples", v.samples}, {"rms", sets}};
}

IdentifyLogs read_identify_logs(const IdentifyCase& c, const std::string& data, const design::FlightLog* data_log,
                                const std::vector<std::string>& validate, const std::string& data_flag,
                                const std::string& validate_flag) {
  IdentifyLogs out;
  const auto load = [&](const std::string& file, const std::string& where) -> const design::FlightLog& {
    auto it = out.read.find(file);
    if (it != out.read.end()) return it->second;
    design::FlightLog log;
    if (data_log && file == data) {
      log = *data_log;
    } else {
      if (!std::filesystem::is_regular_file(file)) throw InputError(where + ": no such file " + file);
      log = read_flight_log(file, c.columns);
    }
    std::string why;
    if (!log.is_valid(&why)) throw InputError(file + ": " + why);
    return out.read.emplace(file, std::move(log)).first->second;
  };
  if (c.logs.empty()) {
    const design::FlightLog& log = load(data, data_flag);
    check_windows(c, log, data);
    out.inputs.push_back({"", log, c.options.windows});
    out.files.push_back(data);
  } else {
    for (std::size_t i = 0; i < c.logs.size(); ++i) {
      const std::string where = c.path + ": identification.logs[" + std::to_string(i) + "]";
      const design::FlightLog& log = load(c.logs[i].file, where + ".file");
      check_windows(where + ".windows", c.logs[i].windows, log, c.logs[i].file);
      out.inputs.push_back({c.logs[i].name, log, c.logs[i].windows});
      out.files.push_back(c.logs[i].file);
    }
  }
  out.validation = c.validation;
  for (const auto& v : validate) out.validation.push_back({std::filesystem::path(v).stem().string(), v, {}, -1});
  for (std::size_t i = 0; i < out.validation.size(); ++i) {
    const ValidationSpec& v = out.validation[i];
    const std::string where = i < c.validation.size()
                                  ? c.path + ": identification.validation.logs[" + std::to_string(i) + "]"
                                  : validate_flag + " " + v.file;
    check_windows(where + ".windows", v.windows, load(v.file, where), v.file);
  }
  return out;
}

design::IdentificationSummary identify_logs(const IdentifyCase& c, const IdentifyLogs& logs,
                                            const design::IdentificationOptions& options) {
  return logs.inputs.size() == 1 && c.logs.empty() ? design::identify(logs.inputs[0].log, options)
                                                    : design::identify(logs.inputs, options);
}

int run_identify(const std::string& case_path, const std::string& data_path, const std::vector<std::string>& validate,
                 const std::string& out_dir) {
  const IdentifyCase c = load_identify_case(case_path);
  if (!c.logs.empty() && !data_path.empty())
    throw InputError("--data " + data_path + ": the case " + case_path +
                     " lists its logs under identification.logs; give the logs there or --data, not both");
  if (c.logs.empty() && data_path.empty())
    throw InputError("qcd identify: --data LOG.csv is required: the case " + case_path +
                     " lists no logs (identification.logs)");
  const IdentifyLogs logs = read_identify_logs(c, data_path, nullptr, validate, "--data", "--validate");
  const std::vector<design::LogInput>& inputs = logs.inputs;
  const std::vector<std::string>& files = logs.files;
  const design::JoinedLogs joined = design::join_logs(inputs);
  design::IdentificationOptions cut = c.options;
  cut.windows = joined.windows;
  const auto segments = design::cut_segments(joined.log, cut);
  if (segments.empty())
    throw InputError(case_path + ": identification.windows: the windows hold no run of at least " +
                     std::to_string(c.options.min_segment_samples) + " samples with motors on in " + files[0]);

  ensure_output_dir(out_dir);
  design::IdentificationOptions opt = c.options;
  opt.progress = true;
  opt.interrupt = &interrupt_flag();
  std::string data_text;
  for (std::size_t l = 0; l < inputs.size(); ++l)
    data_text += (l ? "; " : "") + (inputs[l].name.empty() ? std::string() : inputs[l].name + " = ") + files[l] + " (" +
                 std::to_string(inputs[l].log.size()) + " samples, " + fmt(inputs[l].log.t.front()) + " to " +
                 fmt(inputs[l].log.t.back()) + " s)";
  std::fprintf(stderr, "identify: %s on %s: %zu segments, %zu free parameters\n", c.name.c_str(), data_text.c_str(),
               segments.size(), opt.free.size());
  design::IdentificationSummary s;
  {
    SigintScope guard;
    s = identify_logs(c, logs, opt);
  }
  if (!s.ok) {
    std::fprintf(stderr, "identify: %s\n", s.message.c_str());
    std::fprintf(stdout, "%s: identification did not run: %s\n", c.name.c_str(), s.message.c_str());
    return kExitOk;
  }

  add_case_warnings(c, &s);

  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  std::vector<std::string> notes;
  if (s.partial) notes.push_back("interrupted by the user (SIGINT or SIGTERM): the results are the best iterate so far, not converged");
  // A fitted vehicle the other commands would reject (e.g. inertias that break
  // the triangle inequality) is not written as one: the report says why.
  std::string vehicle_problem;
  const bool vehicle_ok = is_valid(s.fitted, &vehicle_problem);
  if (!vehicle_ok)
    notes.push_back("vehicle.yaml not written: the fitted vehicle is not physical (" + vehicle_problem +
                    "); see the identifiability section");

  // Prediction on held-out data (validate_fit).
  const std::vector<design::ValidationResult> results = validate_fit(c, s, logs.validation, logs.read);
  for (const auto& r : results) std::fprintf(stdout, "validation %s\n", r.brief().c_str());

  const auto plots = make_plots(s, out_dir, &notes);
  const auto vplots = validation_plots(results, out_dir, &notes);
  const auto curve_plots = thrust_curve_plot(c, s, out_dir, &notes);
  reports::Document report = make_report(c, s, joined.log, data_text, plots, results, vplots, notes, curve_plots);
  report.navigation(reports::report_navigation(out_dir));

  std::vector<std::vector<double>> rows;
  rows.reserve(s.t.size());
  for (std::size_t k = 0; k < s.t.size(); ++k)
    rows.push_back({s.t[k], double(s.window_of_sample[k] + 1), s.measured[k](0), s.predicted[k](0), s.measured[k](1),
                    s.predicted[k](1), s.measured[k](2), s.predicted[k](2), s.measured[k](3), s.predicted[k](3)});
  write_file_atomic(out_dir + "/fit.csv",
                    format_csv({"t", "window", "gyro_x", "gyro_x_pred", "gyro_y", "gyro_y_pred", "gyro_z", "gyro_z_pred",
                                "specific_force_z", "specific_force_z_pred"},
                               rows));
  if (vehicle_ok) {
    const std::string source = "qcd identify " + case_path + (data_path.empty() ? "" : " --data " + data_path);
    write_file_atomic(out_dir + "/vehicle.yaml", vehicle_yaml(s, source));
  } else {
    std::error_code ec;
    fs::remove(out_dir + "/vehicle.yaml", ec);
    std::fprintf(stderr, "identify: vehicle.yaml not written: the fitted vehicle is not physical (%s)\n",
                 vehicle_problem.c_str());
  }
  write_file_atomic(out_dir + "/report.md", report.markdown());
  write_file_atomic(out_dir + "/index.html", report.html());
  nlohmann::json j = identification_json(c, s, files, results);
  j["vehicle_file"] = vehicle_ok ? nlohmann::json("vehicle.yaml") : nlohmann::json(nullptr);  // problem: in j
  write_file_atomic(out_dir + "/identification.json", j.dump(2) + "\n");

  std::printf("%s", s.brief_report().c_str());
  for (const auto& w : s.warnings) std::printf("WARNING: %s\n", w.c_str());
  std::printf("specific-force RMS residual %.6g m/s^2, hover command %.6g; results in %s\n", s.signals[3].rms,
              design::hover_command(s.fitted), out_dir.c_str());
  return kExitOk;
}

}  // namespace qcd::app
