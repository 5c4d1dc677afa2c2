// `qcd falsify CASE.yaml --out DIR` (issue 16): searches the case's
// uncertainty for the smallest robustness of each requirement (SPEC §11)
// and writes DIR/falsification.json, each counterexample's trajectory.csv,
// DIR/report.md and DIR/index.html. Ctrl-C keeps the best so far ("partial").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>

#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/falsification_json.hpp"
#include "app/falsify_case.hpp"
#include "app/interrupt.hpp"
#include "app/requirements_case.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;

std::string g(double v) {
  if (std::isinf(v)) return v < 0 ? "−∞" : "+∞";
  return format_number(v, 6);
}

std::string point_text(const verify::FalsifyOptions& o, const std::vector<double>& x) {
  std::string s;
  for (std::size_t k = 0; k < o.space.size(); ++k) {
    const std::string unit = o.space[k].unit();
    s += (s.empty() ? "" : ", ") + o.space[k].name() + " = " + g(x[k]) + (unit.empty() ? "" : " " + unit);
  }
  return s;
}

}  // namespace

int run_falsify(const std::string& case_path, const std::string& out_dir, bool plots) {
  const FalsifyCase fc = load_falsify_case(case_path);
  ensure_output_dir(out_dir);
  verify::FalsifyOptions o = fc.options;
  SigintScope sigint;
  o.interrupt = &interrupt_flag();
  o.progress = [](const verify::FalsifyProgress& p) {
    if (std::isfinite(p.best))
      std::fprintf(stderr, "falsify: %s, %ld simulations, lowest robustness %.6g, %.1f s\n", p.stage.c_str(),
                   p.simulations, p.best, p.seconds);
    else
      std::fprintf(stderr, "falsify: %s, %ld simulations, %.1f s\n", p.stage.c_str(), p.simulations, p.seconds);
  };
  std::fprintf(stderr, "falsify: %zu requirements over %zu dimensions, budget %ld simulations / %.0f s\n",
               o.requirements.size(), o.space.size(), o.max_simulations, o.time_limit);
  const verify::FalsifySummary sum = verify::falsify(o);
  if (!sum.is_valid()) {
    std::fprintf(stderr, "qcd falsify: %s: %s\n", case_path.c_str(), sum.message.c_str());
    return kExitBadInput;
  }
  fs::create_directories(out_dir);
  if (!plots) remove_stale_figures(out_dir);

  // Each counterexample's trajectory, flown again in double at its point.
  json reqs = json::object();
  reports::Document rep("Falsification — " + fc.name);
  std::vector<std::string> figure_notes;
  std::vector<std::vector<std::string>> rows;
  int counterexamples = 0;
  for (std::size_t r = 0; r < sum.requirements.size(); ++r) {
    const verify::RequirementOutcome& q = sum.requirements[r];
    CounterexampleRun run;
    json j = requirement_entry(sum, o, r, out_dir, &run);
    if (run.flown) ++counterexamples;
    if (run.flown && plots) {
      // Each comparison of the requirement over the counterexample's run:
      // the signal against its band (both sides of the comparison).
      const std::vector<std::string> names = run_signal_names(o.envelope.has_value());
      const SignalTable<double> table = requirement_table(run.record, run.rows, o.envelope);
      reports::Plot plot;
      plot.title = q.name + ": " + q.formula + " (robustness " + g(q.worst) + ")";
      plot.xlabel = "t (s)";
      plot.ylabel = "SI units, rad";
      for (const PredicateSides& side : predicate_sides(o.requirements[r].formula, table, names)) {
        reports::Series a, b;
        // Required: lhs ≥ rhs (or ≤), wherever the formula's windows look.
        a.title = side.lhs_text + (side.ge ? "  (required ≥ the dashed line)" : "  (required ≤ the dashed line)");
        b.title = side.rhs_text;
        b.style = "lines dashtype 2";
        a.x = b.x = run.record.t;
        a.y = side.lhs;
        b.y = side.rhs;
        plot.series.push_back(reports::decimate(a));
        plot.series.push_back(reports::decimate(b));
      }
      std::string error;
      const std::string file = "counterexample_" + slug(q.name) + ".svg";
      if (!plot.series.empty() && reports::render_svg(plot, out_dir + "/" + file, &error))
        figure_notes.push_back(file);
      else if (!error.empty())
        rep.paragraph("Plot of " + q.name + " skipped: " + error);
    }
    reqs[q.name] = j;
    rows.push_back({q.name, q.formula, g(q.worst), g(q.screen_best), q.counterexample ? "yes" : "no",
                    sum.points.empty() ? "—" : sum.points[q.point].source,
                    q.first_counterexample_simulation > 0 ? std::to_string(q.first_counterexample_simulation) : "—",
                    sum.points.empty() ? "—" : point_text(o, sum.points[q.point].x)});
  }
  // How the lowest robustness fell, for the figure (falsification.json's "history").
  std::vector<reports::Series> fall(sum.requirements.size());
  for (const RobustnessStep& step : robustness_history(sum)) {
    fall[step.requirement].x.push_back(double(step.simulation));
    fall[step.requirement].y.push_back(step.worst);
  }
  const json doc = falsification_document(sum, o, case_path, reqs);

  // Report: the verdict first.
  std::string verdict = counterexamples > 0
                            ? "Verdict: " + std::to_string(counterexamples) + " of " +
                                  std::to_string(sum.requirements.size()) + " requirements falsified"
                            : "Verdict: no counterexample found for any of the " +
                                  std::to_string(sum.requirements.size()) + " requirements";
  verdict += " in " + std::to_string(sum.simulations) + " simulations (" + format_number(sum.seconds, 3) + " s, " +
             std::string(termination_name(sum.termination)) + (sum.partial() ? ", PARTIAL" : "") +
             "). A search finds counterexamples; it never proves that none exists.";
  rep.paragraph(verdict);
  rep.paragraph("Plant flown: " + plant_description(o.scenario.plant) + ". Robustness is SPEC §11's exact value of a "
                "double run (> 0: satisfied); the descents follow the smooth robustness (τ = " +
                g(o.temperature) + ") with its Jet gradient and every point they reach is re-scored exactly.");
  rep.heading(1, "Requirements");
  rep.table({"requirement", "formula", "worst robustness", "screen's best", "counterexample", "found by",
             "first counterexample (simulation)", "point"},
            rows);
  for (const auto& f : figure_notes) rep.image(f, "The signals the requirement reads over its worst run");
  if (sum.skipped_unphysical > 0)
    rep.paragraph(std::to_string(sum.skipped_unphysical) + " screen points were not flown: their inertias break "
                  "Jxx + Jyy >= Jzz or a companion (no such vehicle exists, SPEC §8).");
  rep.heading(1, "Search space");
  {
    std::vector<std::vector<std::string>> srows;
    for (const auto& d : o.space)
      srows.push_back({d.name(), "[" + g(d.lower) + ", " + g(d.upper) + "]", d.unit(),
                       d.differentiable() ? "gradient" : "screen only"});
    rep.table({"dimension", "range", "unit", "searched by"}, srows);
  }
  if (plots && !sum.points.empty()) {
    reports::Plot plot;
    plot.title = "Lowest robustness found so far";
    plot.xlabel = "simulations flown (count)";
    plot.ylabel = "lowest robustness so far (requirement's units)";
    for (std::size_t r = 0; r < fall.size(); ++r) {
      fall[r].title = sum.requirements[r].name;
      fall[r].style = "steps";
      // −∞ (a diverged run) is drawn at the lowest finite value reached.
      double floor = 0.0;
      for (double v : fall[r].y)
        if (std::isfinite(v)) floor = std::min(floor, v);
      for (double& v : fall[r].y)
        if (!std::isfinite(v)) v = floor;
      if (!fall[r].x.empty()) {
        fall[r].x.push_back(double(sum.simulations));
        fall[r].y.push_back(fall[r].y.back());
        plot.series.push_back(fall[r]);
      }
    }
    std::string error;
    if (reports::render_svg(plot, out_dir + "/robustness_history.svg", &error))
      rep.image("robustness_history.svg", "How the lowest robustness of each requirement fell over the search");
    else if (!error.empty())
      rep.paragraph("Plot skipped: " + error);
  }
  rep.heading(1, "Reproduce");
  rep.code("qcd falsify " + case_path + " --out " + out_dir);
  write_file_atomic(out_dir + "/falsification.json", doc.dump(2) + "\n");
  rep.navigation(reports::report_navigation(out_dir));
  write_file_atomic(out_dir + "/report.md", rep.markdown());
  write_file_atomic(out_dir + "/index.html", rep.html());
  std::printf("%s", sum.brief_report().c_str());
  return kExitOk;
}

}  // namespace qcd::app
