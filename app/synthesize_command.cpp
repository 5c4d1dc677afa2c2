// `qcd synthesize CASE.yaml --out DIR [--fit DATA.csv]` (issue 5): gain
// synthesis over the case's scenarios, or fitting gains and orders to a
// recorded response. Writes DIR/gains.yaml (drop-in for a case's
// controller gains), DIR/report.md, DIR/index.html, DIR/cost.svg and
// DIR/synthesis.json (or fit.json). Ctrl-C stops after the current
// iteration and writes the best iterate, marked partial.
#include <atomic>
#include <cmath>
#include <optional>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/commands.hpp"
#include "app/interrupt.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/fit_json.hpp"
#include "app/controller_file.hpp"
#include "app/synthesize_case.hpp"
#include "loop/synthesis_stall.hpp"
#include "app/closed_loop_case.hpp"
#include "core/closed_loop.hpp"
#include "core/disturbance_model.hpp"
#include "reports/closed_loop_plots.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {

std::string num(double v) { return reports::format_number(v); }
nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json jopt(const std::optional<double>& v) { return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr); }

std::string cost_plot(const std::vector<design::IterationRecord>& it, const std::string& dir, reports::Document* doc) {
  reports::Plot p;
  p.title = "cost per iteration";
  p.xlabel = "Ceres iteration (count)";
  p.ylabel = "cost ½Σr² (dimensionless)";
  p.logy = true;
  reports::Series s;
  s.title = "cost of the accepted iterates";
  s.style = "linespoints";
  for (const auto& r : it) {
    // A rejected step's cost is not an iterate's (Ceres gives DBL_MAX when the trial run failed).
    if (!(r.cost > 0.0) || !r.successful) continue;
    s.x.push_back(r.iteration);
    s.y.push_back(r.cost);
  }
  p.series.push_back(s);
  std::string error;
  if (s.x.size() >= 1 && reports::render_svg(p, (std::filesystem::path(dir) / "cost.svg").string(), &error)) {
    doc->image("cost.svg", "Cost of each accepted Ceres iterate (log scale; rejected steps are in the table below): "
                           "a curve that flattens early means the iteration limit did not bind");
    return "cost.svg";
  }
  doc->paragraph("Cost plot skipped: " + (error.empty() ? std::string("no iterations") : error));
  return "";
}

/// The scenarios flown again with the case's and the synthesised gains
/// (issue 35: the report showed their RMSE only), each scenario's channels
/// side by side: DIR/response_<n>_<channel>.svg. The first three scenarios.
void response_plots(const design::SynthesisOptions& o, const design::SynthesisSummary& s, const std::string& dir,
                    reports::Document* doc) {
  std::vector<std::string> notes;
  for (std::size_t i = 0; i < o.scenarios.size() && i < 3; ++i) {
    const design::DesignScenario& sc = o.scenarios[i];
    const auto fly = [&](const ControllerConfig<double>& config, const std::string& label) {
      ClosedLoopRecord rec;
      rec.reserve(std::size_t(sc.sim.steps()) + 1);
      DisturbanceModel<double> dist(sc.disturbances, sc.plant);
      const auto reference = [&](double t) { return to_flight_reference<double>(qcd::evaluate(sc.trajectory, t)); };
      const SimResult r = run_closed_loop(sc.plant, config, reference, dist, sc.sim, sc.x0,
                                          [&](const ClosedLoopView<double>& v) { rec.add(v); });
      return run_signals(rec, label + (r.status == SimStatus::ok ? "" : " (diverged)"));
    };
    const reports::RunSignals ref = reports::sampled_reference(sc.sim.duration, 2001, [&](double t) {
      const Reference r = qcd::evaluate(sc.trajectory, t);
      return std::array<double, 3>{r.pos(2), r.pos(0), r.pos(1)};
    });
    const std::string title = sc.name.empty() ? "scenario " + std::to_string(i + 1) : sc.name;
    const auto files = reports::plot_comparison({fly(s.initial, "case gains (before)"), fly(s.final, "synthesised (after)")},
                                                dir, "response_" + std::to_string(i + 1), title, &notes, &ref);
    for (const auto& f : files)
      doc->image(f, title + ", before and after the synthesis. " + reports::figure_caption(f) + ".");
  }
  for (const auto& n : notes) doc->paragraph("Plots: " + n + ".");
}

void iteration_table(const std::vector<design::IterationRecord>& it, reports::Document* doc) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& r : it)
    rows.push_back({std::to_string(r.iteration),
                    r.cost < 1e300 ? num(r.cost) : "— (the trial run failed)",  // Ceres reports DBL_MAX
                    num(r.gradient_norm), num(r.step_norm), r.successful ? "yes" : "no", num(r.seconds)});
  doc->table({"iteration", "cost", "max |gradient|", "|step|", "accepted", "time (s)"}, rows);
}

void inequality_table(const std::vector<design::Inequality>& before, const std::vector<design::Inequality>& after,
                      reports::Document* doc) {
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < after.size(); ++i) {
    const auto& b = before[i];
    const auto& a = after[i];
    rows.push_back({std::string(kChannelNames[std::size_t(a.channel)]), a.text, num(b.value), num(b.bound),
                    b.holds() ? "holds" : "VIOLATED", num(a.value), num(a.bound), num(100.0 * a.margin()) + " %",
                    a.holds() ? "holds" : "VIOLATED"});
  }
  doc->table({"channel", "inequality (SPEC §8)", "before: value", "bound", "", "after: value", "bound", "margin", ""}, rows);
}

nlohmann::json evaluation_json(const design::ScenarioEvaluation& e) {
  nlohmann::json m = nlohmann::json::object();
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelMetrics& x = e.metrics[std::size_t(c)];
    m[std::string(kChannelNames[std::size_t(c)])] = {
        {"rise_time", jopt(x.rise_time)},         {"overshoot", jopt(x.overshoot)},
        {"settling_time", jopt(x.settling_time)}, {"steady_state_error", jopt(x.steady_state_error)},
        {"rmse", jopt(x.rmse)},                   {"control_effort", jopt(x.control_effort)},
        {"chattering", jopt(x.chattering)}};
  }
  return {{"scenario", e.name},
          {"status", e.result.status == SimStatus::ok ? "ok" : "diverged"},
          {"diverged_at", e.result.status == SimStatus::ok ? nlohmann::json(nullptr) : nlohmann::json(e.result.diverged_at)},
          {"summed_rmse", jnum(e.summed_rmse)},
          {"metrics", m}};
}

nlohmann::json inequalities_json(const std::vector<design::Inequality>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& q : v)
    out.push_back({{"channel", std::string(kChannelNames[std::size_t(q.channel)])}, {"inequality", q.text},
                   {"value", q.value}, {"bound", q.bound}, {"holds", q.holds()}, {"margin", jnum(q.margin())}});
  return out;
}

nlohmann::json iterations_json(const std::vector<design::IterationRecord>& it) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : it)
    out.push_back({{"iteration", r.iteration}, {"cost", r.cost}, {"gradient_norm", r.gradient_norm},
                   {"step_norm", r.step_norm}, {"accepted", r.successful}, {"seconds", r.seconds}});
  return out;
}

/// The case's own value of a synthesis parameter ("z.lambda", "a"), or NaN.
double case_value(const ControllerConfig<double>& c, const std::string& name) {
  const auto field = [](const ChannelGains<double>& g, const std::string& f) {
    if (f == "kp") return g.kp;
    if (f == "ki") return g.ki;
    if (f == "kd") return g.kd;
    if (f == "kf") return g.kf;
    if (f == "lambda") return g.lambda;
    if (f == "k") return g.k;
    if (f == "gamma") return g.gamma;
    if (f == "eta") return g.eta;
    if (f == "a") return g.a;
    if (f == "b") return g.b;
    return std::numeric_limits<double>::quiet_NaN();
  };
  const auto dot = name.find('.');
  if (dot == std::string::npos) return field(c.gains[0], name);  // the shared orders a, b
  for (int ch = 0; ch < kChannelCount; ++ch)
    if (name.compare(0, dot, kChannelNames[std::size_t(ch)]) == 0 && dot == kChannelNames[std::size_t(ch)].size())
      return field(c.gains[std::size_t(ch)], name.substr(dot + 1));
  return std::numeric_limits<double>::quiet_NaN();
}

void write_report(const std::string& dir, reports::Document doc) {
  doc.navigation(reports::report_navigation(dir));
  write_file_atomic((std::filesystem::path(dir) / "report.md").string(), doc.markdown());
  write_file_atomic((std::filesystem::path(dir) / "index.html").string(), doc.html());
}

/// Ran, no usable result (exit 3): the reason on stderr and in DIR/`json_name`
/// (with the costs Ceres evaluated; −1, never evaluated, is null), and no
/// gains.yaml — not even one left from an earlier run.
template <class Summary>
int no_usable_result(const Summary& s, const std::string& reason, const std::string& out_dir,
                     const std::string& json_name, const std::string& command, const std::string& case_path) {
  const auto cost = [](double v) { return v >= 0.0 ? jnum(v) : nlohmann::json(nullptr); };
  const nlohmann::json j = {{"usable", false},
                            {"no_result", reason},
                            {"termination", s.termination},
                            {"initial_cost", cost(s.initial_cost)},
                            {"final_cost", cost(s.final_cost)},
                            {"partial", s.partial},
                            {"seconds", s.seconds}};
  write_file_atomic((std::filesystem::path(out_dir) / json_name).string(), j.dump(2) + "\n");
  std::error_code ec;
  std::filesystem::remove(std::filesystem::path(out_dir) / "gains.yaml", ec);
  std::fprintf(stderr, "%s: %s: no usable result: %s\n", command.c_str(), case_path.c_str(), reason.c_str());
  return kExitNoResult;
}

int run_synthesis(const Case& c, const std::string& out_dir) {
  design::SynthesisOptions o = read_synthesis(c);  // all validation before any output
  ensure_output_dir(out_dir);
  SigintScope sigint;
  o.progress = true;
  o.interrupt = &interrupt_flag();
  std::fprintf(stderr, "synthesize: %s, %zu scenarios; Ctrl-C stops and keeps the best iterate\n",
               std::string(to_string(o.space.initial.type)).c_str(), o.scenarios.size());
  const design::SynthesisSummary s = design::synthesize(o);
  if (s.termination.rfind("invalid options: ", 0) == 0) throw InputError(c.path + ": synthesis: " + s.termination);
  std::filesystem::create_directories(out_dir);
  const std::string no_result = synthesis_no_result(s);
  if (!no_result.empty()) return no_usable_result(s, no_result, out_dir, "synthesis.json", "qcd synthesize", c.path);

  double before_sum = 0.0, after_sum = 0.0;
  for (std::size_t i = 0; i < s.before.size(); ++i) {
    before_sum += s.before[i].summed_rmse;
    after_sum += s.after[i].summed_rmse;
  }
  const double reduction = 100.0 * (1.0 - after_sum / before_sum);

  char comment[512];
  std::snprintf(comment, sizeof comment,
                "qcd synthesize %s (%s)%s\ncost %.6g -> %.6g; summed RMSE over %zu scenarios %.6g -> %.6g (%.1f %% lower)",
                c.path.c_str(), std::string(to_string(o.space.initial.type)).c_str(), s.partial ? " PARTIAL (interrupted)" : "",
                s.initial_cost, s.final_cost, s.before.size(), before_sum, after_sum, reduction);
  // The law the "after" runs flew: the case's settings with the synthesised gains, at the case's period.
  write_file_atomic((std::filesystem::path(out_dir) / "gains.yaml").string(),
                    controller_file_yaml(synthesized_controller_file(s.final, c), comment));

  nlohmann::json j;
  j["partial"] = s.partial;
  j["usable"] = s.usable;
  j["termination"] = s.termination;
  if (const std::string stall = loop::synthesis_stall(s.iterations, s.termination); !stall.empty()) j["stall"] = stall;
  j["initial_cost"] = s.initial_cost;
  j["final_cost"] = s.final_cost;
  j["iterations"] = iterations_json(s.iterations);
  j["gradient_check"] = {{"done", s.gradient_check.done},
                         {"worst_relative_difference", s.gradient_check.worst_relative_difference},
                         {"worst_parameter", s.gradient_check.worst_parameter}};
  j["jet_size"] = s.jet_size;
  j["normalise_tracking"] = o.weights.normalise_tracking;
  j["seconds"] = s.seconds;
  nlohmann::json params = nlohmann::json::object();
  for (std::size_t i = 0; i < s.names.size(); ++i) params[s.names[i]] = {{"initial", s.initial_values[i]}, {"final", s.final_values[i]}};
  j["parameters"] = params;
  j["summed_rmse"] = {{"before", jnum(before_sum)}, {"after", jnum(after_sum)}, {"reduction_percent", jnum(reduction)}};
  nlohmann::json sc = nlohmann::json::array();
  for (std::size_t i = 0; i < s.before.size(); ++i) sc.push_back({{"before", evaluation_json(s.before[i])}, {"after", evaluation_json(s.after[i])}});
  j["scenarios"] = sc;
  j["inequalities_before"] = inequalities_json(s.inequalities_before);
  j["inequalities_after"] = inequalities_json(s.inequalities_after);
  write_file_atomic((std::filesystem::path(out_dir) / "synthesis.json").string(), j.dump(2) + "\n");

  reports::Document doc("Gain synthesis — " + c.name);
  {
    // Verdict first (issue 19): what the gains do, in one sentence.
    std::size_t diverged = 0;
    for (const auto& e : s.after) diverged += e.result.status == SimStatus::ok ? 0 : 1;
    std::string violated;
    for (const auto& q : s.inequalities_after)
      if (!q.holds()) violated += (violated.empty() ? "" : ", ") + std::string(kChannelNames[std::size_t(q.channel)]) + " " + q.text;
    std::string v = s.partial ? "Verdict (PARTIAL: interrupted, the best iterate so far): " : "Verdict: ";
    v += "the synthesised gains " + std::string(after_sum < before_sum ? "lower" : "do not lower") +
         " the summed RMSE over the " + std::to_string(s.before.size()) + " scenarios, " + num(before_sum) + " → " +
         num(after_sum) + (reduction >= 0.0 ? " (" + num(reduction) + " % lower)" : " (" + num(-reduction) + " % higher)");
    if (diverged) v += "; " + std::to_string(diverged) + " scenario(s) DIVERGE with them";
    v += violated.empty() ? "; every nominal SPEC §8 inequality holds with them" : "; nominal SPEC §8 inequalities VIOLATED: " + violated;
    v += s.usable ? "." : "; Ceres found no usable step (" + s.termination + ").";
    if (const std::string stall = loop::synthesis_stall(s.iterations, s.termination); !stall.empty())
      v += " NOTE: " + stall + ".";
    doc.paragraph(v);
  }
  doc.paragraph("Case " + c.path + ", controller " + std::string(to_string(o.space.initial.type)) + ", " +
                std::to_string(s.names.size()) + " free parameters (Jet width " + std::to_string(s.jet_size) + "), " +
                std::to_string(o.scenarios.size()) + " scenarios. Design runs: controller period " +
                num(o.dt_ctrl > 0 ? o.dt_ctrl : o.scenarios[0].sim.dt_ctrl) + " s, switching replaced by tanh(·/Φ) where the case uses sign, " +
                "tilt limit and anti-windup smoothed (a smooth saturation and gate instead of the clip and switch), " +
                (o.weights.normalise_tracking ? "each scenario's mean squared error per channel divided by its RMSE at the start, " : "") +
                "SOE tolerance " + num(o.fractional_tolerance) + ", " + std::to_string(o.samples) +
                " residual samples per scenario. Before/after metrics are simulated at each scenario's own settings. "
                "Plant of every scenario (SPEC section 2): " + plant_description(o.scenarios.front().plant) + ".");
  if (s.partial) doc.paragraph("PARTIAL: interrupted by Ctrl-C; the gains are the best iterate reached.");
  doc.paragraph("Termination: " + s.termination + ". Cost " + num(s.initial_cost) + " → " + num(s.final_cost) +
                ". Summed RMSE (all channels, all scenarios) " + num(before_sum) + " → " + num(after_sum) + " (" +
                num(reduction) + " % lower). Wall time " + num(s.seconds) + " s.");
  if (s.gradient_check.done)
    doc.paragraph("Jacobian check at the first iterate: worst relative difference between the automatic-differentiation "
                  "Jacobian and central differences " + num(s.gradient_check.worst_relative_difference) + " (" +
                  s.gradient_check.worst_parameter + "), " + num(s.gradient_check.seconds) + " s.");
  doc.heading(1, "Parameters");
  {
    // "case" is what the "before" runs fly; "start" is where Ceres starts: the
    // case's value moved into the synthesis bounds where it lies outside them.
    std::vector<std::vector<std::string>> rows;
    int moved = 0;
    for (std::size_t i = 0; i < s.names.size(); ++i) {
      const double own = case_value(s.initial, s.names[i]);
      moved += own != s.initial_values[i] ? 1 : 0;
      rows.push_back({s.names[i], num(own), num(s.initial_values[i]), num(s.final_values[i])});
    }
    doc.paragraph("The \"before\" runs fly the case's gains; Ceres starts from them moved into the synthesis bounds "
                  "(k ≥ (1 + margin)·d⁺/β, λ above its stability bound, the case's own bounds): " +
                  std::to_string(moved) + " of " + std::to_string(s.names.size()) + " parameters moved.");
    doc.table({"parameter", "case", "start", "synthesised"}, rows);
  }
  doc.heading(1, "Scenarios: RMSE before and after");
  {
    std::vector<std::vector<std::string>> rows;
    for (std::size_t i = 0; i < s.before.size(); ++i)
      for (int k = 0; k < 2; ++k) {
        const auto& e = k == 0 ? s.before[i] : s.after[i];
        std::vector<std::string> row = {e.name, k == 0 ? "before" : "after",
                                        e.result.status == SimStatus::ok ? "ok" : "diverged at " + num(e.result.diverged_at)};
        for (int ch = 0; ch < kChannelCount; ++ch) row.push_back(num(e.metrics[std::size_t(ch)].rmse.value_or(NAN)));
        row.push_back(num(e.summed_rmse));
        rows.push_back(row);
      }
    doc.table({"scenario", "gains", "status", "RMSE phi", "theta", "psi", "z", "x", "y", "sum"}, rows);
  }
  doc.heading(1, "Time responses before and after");
  if (s.partial)  // interrupted: no more flights (Ctrl-C ends the command at once)
    doc.paragraph("Not flown: the synthesis was interrupted.");
  else
    response_plots(o, s, out_dir, &doc);
  doc.heading(1, "Cost per iteration");
  cost_plot(s.iterations, out_dir, &doc);
  iteration_table(s.iterations, &doc);
  doc.heading(1, "Nominal stability inequalities (SPEC §8)");
  doc.paragraph("d+ per channel from the case: " + [&] {
    std::string t;
    for (int ch = 0; ch < kChannelCount; ++ch)
      t += std::string(ch ? ", " : "") + std::string(kChannelNames[std::size_t(ch)]) + " " + num(o.space.d_plus(ch));
    return t;
  }() + ". Margin = value/bound − 1.");
  inequality_table(s.inequalities_before, s.inequalities_after, &doc);
  doc.heading(1, "Ceres FullReport");
  doc.code(s.full_report);
  write_report(out_dir, doc);
  if (const std::string stall = loop::synthesis_stall(s.iterations, s.termination); !stall.empty())
    std::fprintf(stderr, "synthesize: %s\n", stall.c_str());
  std::fprintf(stderr, "synthesize: summed RMSE %.4g -> %.4g (%.1f %% lower)%s; wrote %s\n", before_sum, after_sum, reduction,
               s.partial ? " [partial]" : "", out_dir.c_str());
  return kExitOk;
}

}  // namespace

nlohmann::json fit_json(const design::FitSummary& s) {
  nlohmann::json params = nlohmann::json::object();
  for (std::size_t i = 0; i < s.names.size(); ++i)
    params[s.names[i]] = {{"initial", s.initial_values[i]}, {"value", s.values[i]}, {"std", jnum(s.std[i])},
                          {"ci95", {jnum(s.values[i] - 1.96 * s.std[i]), jnum(s.values[i] + 1.96 * s.std[i])}}};
  return {{"parameters", params},           {"covariance_ok", s.covariance_ok},
          {"residual_scale", s.residual_scale}, {"rms_residual", s.rms_residual},
          {"residuals", s.residuals},       {"initial_cost", s.initial_cost},
          {"final_cost", s.final_cost},     {"partial", s.partial},
          {"termination", s.termination},   {"iterations", iterations_json(s.iterations)},
          {"gradient_check", {{"done", s.gradient_check.done},
                              {"worst_relative_difference", s.gradient_check.worst_relative_difference},
                              {"worst_parameter", s.gradient_check.worst_parameter}}},
          {"seconds", s.seconds}};
}

namespace {

int run_fit(const Case& c, const std::string& out_dir, const std::string& data) {
  design::FitOptions o = read_fit(c, data);
  ensure_output_dir(out_dir);
  SigintScope sigint;
  o.progress = true;
  o.interrupt = &interrupt_flag();
  const design::FitSummary s = design::fit(o);
  if (s.termination.rfind("invalid options: ", 0) == 0) throw InputError(c.path + ": fit: " + s.termination);
  std::filesystem::create_directories(out_dir);
  const std::string no_result = fit_no_result(s);
  if (!no_result.empty()) return no_usable_result(s, no_result, out_dir, "fit.json", "qcd synthesize --fit", c.path);
  char comment[256];
  std::snprintf(comment, sizeof comment, "qcd synthesize %s --fit (%zu free)%s\nrms residual %.4g sigma",
                c.path.c_str(), s.names.size(), s.partial ? " PARTIAL (interrupted)" : "", s.rms_residual);
  write_file_atomic((std::filesystem::path(out_dir) / "gains.yaml").string(),
                    controller_file_yaml(synthesized_controller_file(s.final, c), comment));
  write_file_atomic((std::filesystem::path(out_dir) / "fit.json").string(), fit_json(s).dump(2) + "\n");
  reports::Document doc("Fit of gains and orders — " + c.name);
  doc.paragraph(std::string(s.partial ? "Verdict (PARTIAL: interrupted, the best iterate so far): " : "Verdict: ") +
                std::to_string(s.names.size()) + " gains and orders fitted to " + std::to_string(s.residuals) +
                " residuals with an RMS whitened residual of " + num(s.rms_residual) +
                " σ (1 is a fit to the data's noise); " +
                (s.covariance_ok ? "standard errors below" : "NO standard errors (the Jacobian is rank-deficient)") + ".");
  doc.paragraph("Case " + c.path + ", data " + (data.empty() ? std::string("(fit.data)") : data) + ", " +
                std::to_string(s.residuals) + " residuals, " + std::to_string(s.names.size()) +
                " free parameters. Plant (SPEC section 2): " + plant_description(c.vehicle) + ".");
  if (s.partial) doc.paragraph("PARTIAL: interrupted by Ctrl-C; the values are the best iterate reached.");
  doc.paragraph("Termination: " + s.termination + ". RMS residual " + num(s.rms_residual) + " σ; covariance " +
                (s.covariance_ok ? "computed" : "FAILED (rank-deficient)") + ", scaled by σ̂ = " + num(s.residual_scale) + ".");
  if (s.gradient_check.done)
    doc.paragraph("Jacobian check at the first iterate: worst relative difference " + num(s.gradient_check.worst_relative_difference) +
                  " (" + s.gradient_check.worst_parameter + ").");
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < s.names.size(); ++i)
    rows.push_back({s.names[i], num(s.initial_values[i]), num(s.values[i]), num(s.std[i])});
  doc.table({"parameter", "start", "fitted", "std"}, rows);
  doc.heading(1, "Cost per iteration");
  cost_plot(s.iterations, out_dir, &doc);
  iteration_table(s.iterations, &doc);
  doc.heading(1, "Ceres FullReport");
  doc.code(s.full_report);
  write_report(out_dir, doc);
  return kExitOk;
}

}  // namespace

int run_synthesize(const std::string& case_path, const std::string& out_dir, const std::string& fit_data) {
  const Case c = load_case(case_path);
  if (!fit_data.empty()) return run_fit(c, out_dir, fit_data);
  return run_synthesis(c, out_dir);
}

}  // namespace qcd::app
