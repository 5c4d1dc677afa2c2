// `qcd montecarlo CASE.yaml --runs N --out DIR` (issue 20): runs drawn from
// the case's falsification space (falsification.space: the same box and
// disturbance space the falsifier searches; its budget keys are not used),
// every run's metrics and requirement robustness in DIR/runs.csv, the
// failure probability of each requirement with its Clopper–Pearson 95 %
// interval and metric percentiles in DIR/montecarlo.json, and a report
// (DIR/index.html, report.md): verdict, percentiles, histograms, the worst
// runs listed and the worst one plotted. Ctrl-C keeps the runs flown so far
// (marked partial).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>

#include <nlohmann/json.hpp>

#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/errors.hpp"
#include "app/falsify_case.hpp"
#include "app/interrupt.hpp"
#include "app/montecarlo_json.hpp"
#include "reports/closed_loop_plots.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"
#include "verify/montecarlo.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;

/// The metrics a campaign reports per channel (name, unit of a step channel, accessor).
struct MetricColumn {
  const char* name;
  std::optional<double> ChannelMetrics::*field;
};
const MetricColumn kMetrics[] = {{"rmse", &ChannelMetrics::rmse},
                                 {"overshoot", &ChannelMetrics::overshoot},
                                 {"settling_time", &ChannelMetrics::settling_time},
                                 {"rise_time", &ChannelMetrics::rise_time},
                                 {"steady_state_error", &ChannelMetrics::steady_state_error}};

std::string g(double v) { return format_number(v, 4); }

/// The q-quantile (0 ≤ q ≤ 1) of sorted values, linear between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
  const double at = q * double(sorted.size() - 1);
  const std::size_t i = std::size_t(at);
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (at - double(i)) * (sorted[i + 1] - sorted[i]);
}

std::string cell(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

verify::MonteCarloOptions montecarlo_options(const FalsifyCase& fc, const std::string& case_path, long runs,
                                             const std::string& sampling, int threads) {
  verify::MonteCarloOptions o;
  o.base = fc.options;
  if (threads > 0) o.base.threads = threads;
  o.runs = runs;
  if (fc.simulation.closed_loop) o.metrics = fc.simulation.closed_loop->metrics;  // the case's `metrics:`
  o.sampling = sampling == "random" ? verify::Sampling::random : verify::Sampling::sobol;
  std::string error;
  if (!o.is_valid(&error)) throw InputError(case_path + ": " + error);
  return o;
}

MonteCarloTables montecarlo_tables(const std::string& case_path, const std::string& sampling,
                                   const verify::MonteCarloOptions& o, const verify::MonteCarloSummary& sum) {
  MonteCarloTables t;
  const std::size_t nr = o.base.requirements.size();
  // Failure probabilities, percentiles.
  json reqs = json::object();
  std::vector<std::vector<std::string>>& req_rows = t.requirement_rows;
  std::string& verdict = t.verdict;
  for (std::size_t q = 0; q < nr; ++q) {
    const long k = sum.failures(q), n = sum.flown;
    const verify::ProportionInterval ci = verify::clopper_pearson(k, n);
    std::size_t worst = sum.runs.size();
    for (std::size_t i = 0; i < sum.runs.size(); ++i)
      if (sum.runs[i].flown && (worst == sum.runs.size() || sum.runs[i].robustness[q] < sum.runs[worst].robustness[q]))
        worst = i;
    const double p = n > 0 ? double(k) / double(n) : std::numeric_limits<double>::quiet_NaN();
    reqs[o.base.requirements[q].name] = {
        {"formula", o.base.requirements[q].formula.text()},
        {"failures", k},
        {"runs", n},
        {"probability", n > 0 ? json(p) : json(nullptr)},
        {"ci95", {ci.lower, ci.upper}},
        {"worst_run", worst < sum.runs.size() ? json(worst) : json(nullptr)},
        {"worst_robustness", worst < sum.runs.size() && std::isfinite(sum.runs[worst].robustness[q])
                                 ? json(sum.runs[worst].robustness[q]) : json(nullptr)}};
    req_rows.push_back({o.base.requirements[q].name, o.base.requirements[q].formula.text(),
                        std::to_string(k) + " / " + std::to_string(n), n > 0 ? g(p) : "—",
                        "[" + g(ci.lower) + ", " + g(ci.upper) + "]",
                        worst < sum.runs.size() ? "run " + std::to_string(worst) + ": " + g(sum.runs[worst].robustness[q]) : "—"});
    verdict += std::string(verdict.empty() ? "" : "; ") + o.base.requirements[q].name + " fails in " +
               std::to_string(k) + " of " + std::to_string(n) + " runs, P(fail) " + (n > 0 ? g(p) : "—") +
               " (95 % interval " + g(ci.lower) + "–" + g(ci.upper) + ")";
  }
  json metrics = json::object();
  std::vector<std::vector<std::string>>& metric_rows = t.metric_rows;
  for (int c = 0; c < kChannelCount; ++c)
    for (const MetricColumn& m : kMetrics) {
      std::vector<double> v;
      for (const auto& r : sum.runs)
        if (r.flown && r.status == SimStatus::ok && (r.metrics[std::size_t(c)].*m.field)) v.push_back(*(r.metrics[std::size_t(c)].*m.field));
      const std::string name = std::string(kChannelNames[std::size_t(c)]) + "." + m.name;
      if (v.empty()) continue;
      std::sort(v.begin(), v.end());
      metrics[name] = {{"runs", v.size()}, {"min", v.front()}, {"p5", quantile(v, 0.05)}, {"p50", quantile(v, 0.5)},
                       {"p95", quantile(v, 0.95)}, {"max", v.back()}};
      metric_rows.push_back({name, std::to_string(v.size()), g(v.front()), g(quantile(v, 0.05)), g(quantile(v, 0.5)),
                             g(quantile(v, 0.95)), g(v.back())});
    }
  long& diverged = t.diverged;
  for (const auto& r : sum.runs) diverged += r.flown && r.status != SimStatus::ok ? 1 : 0;
  t.document = {{"case", case_path},
                {"sampling", sampling},
                {"seed", o.base.seed},
                {"runs_drawn", sum.runs.size()},
                {"runs_flown", sum.flown},
                {"unphysical", sum.unphysical},
                {"diverged", diverged},
                {"partial", sum.partial()},
                {"requirements", reqs},
                {"metrics", metrics},
                {"interval", "Clopper-Pearson 95 % (exact binomial; assumes independent draws: with Sobol points "
                             "it is conservative)"}};
  return t;
}

int run_montecarlo(const std::string& case_path, const std::string& out_dir, long runs, const std::string& sampling,
                   int threads, bool plots) {
  const FalsifyCase fc = load_falsify_case(case_path);
  verify::MonteCarloOptions o = montecarlo_options(fc, case_path, runs, sampling, threads);
  ensure_output_dir(out_dir);
  SigintScope sigint;
  o.base.interrupt = &interrupt_flag();
  std::mutex io;
  auto last = std::chrono::steady_clock::now();
  const auto start = last;
  o.progress = [&](long done, long total) {
    std::lock_guard<std::mutex> lock(io);
    const auto now = std::chrono::steady_clock::now();
    if (done != total && std::chrono::duration<double>(now - last).count() < 2.0) return;
    last = now;
    std::fprintf(stderr, "montecarlo: %ld/%ld runs, %.1f s\n", done, total,
                 std::chrono::duration<double>(now - start).count());
  };
  std::fprintf(stderr, "montecarlo: %ld %s runs over %zu dimensions on %d threads; Ctrl-C stops and keeps the runs so far\n",
               runs, sampling.c_str(), o.base.space.size(), o.base.threads);
  const verify::MonteCarloSummary sum = verify::monte_carlo(o);
  if (!sum.is_valid()) throw InputError(case_path + ": " + sum.message);
  if (!plots) remove_stale_figures(out_dir);
  const std::size_t nr = o.base.requirements.size();

  // runs.csv: one row per drawn point (empty cells: a metric that does not exist).
  {
    std::vector<std::string> cols{"run"};
    for (const auto& d : o.base.space) cols.push_back(d.name());
    cols.push_back("status");
    cols.push_back("diverged_at");
    for (const auto& q : o.base.requirements) cols.push_back(q.name + "_robustness");
    for (int c = 0; c < kChannelCount; ++c)
      for (const MetricColumn& m : kMetrics) cols.push_back(std::string(kChannelNames[std::size_t(c)]) + "_" + m.name);
    std::string text;
    for (std::size_t i = 0; i < cols.size(); ++i) text += (i ? "," : "") + cols[i];
    text += '\n';
    for (std::size_t i = 0; i < sum.runs.size(); ++i) {
      const verify::MonteCarloRun& r = sum.runs[i];
      text += std::to_string(i);
      // Appends, not "," + … (GCC 12's -Wrestrict false positive on such chains).
      for (double v : r.x) (text += ',') += cell(v);
      text += std::string(",") + (!r.physical ? "unphysical" : !r.flown ? "not_run" : r.status == SimStatus::ok ? "ok" : "diverged");
      (text += ',') += r.flown && r.status != SimStatus::ok ? cell(r.diverged_at) : std::string();
      for (std::size_t q = 0; q < nr; ++q) (text += ',') += r.flown ? cell(r.robustness[q]) : std::string();
      for (int c = 0; c < kChannelCount; ++c)
        for (const MetricColumn& m : kMetrics) {
          const std::optional<double>& v = r.metrics[std::size_t(c)].*m.field;
          (text += ',') += r.flown && v ? cell(*v) : std::string();
        }
      text += '\n';
    }
    if (sum.partial()) text += "# PARTIAL: interrupted by the user (SIGINT or SIGTERM); rows with status not_run were not flown\n";
    write_file_atomic(out_dir + "/runs.csv", text);
  }

  const MonteCarloTables tables = montecarlo_tables(case_path, sampling, o, sum);
  const json& reqs = tables.document["requirements"];
  const std::vector<std::vector<std::string>>& req_rows = tables.requirement_rows;
  const std::vector<std::vector<std::string>>& metric_rows = tables.metric_rows;
  const std::string& verdict = tables.verdict;
  const long diverged = tables.diverged;
  write_file_atomic(out_dir + "/montecarlo.json", tables.document.dump(1) + "\n");

  // Report.
  reports::Document rep("Monte Carlo — " + fc.name);
  rep.navigation(reports::report_navigation(out_dir));
  rep.paragraph(std::string(sum.partial() ? "Verdict (PARTIAL: interrupted): " : "Verdict: ") + verdict + ". " +
                std::to_string(sum.flown) + " runs flown (" + std::to_string(diverged) + " diverged, " +
                std::to_string(sum.unphysical) + " unphysical points not flown).");
  std::string space;
  for (const auto& d : o.base.space)
    space += (space.empty() ? "" : ", ") + d.name() + " ∈ [" + g(d.lower) + ", " + g(d.upper) + "]" +
             (d.unit().empty() ? "" : " " + d.unit());
  rep.paragraph("Case " + case_path + "; " + std::to_string(sum.runs.size()) + " points drawn (" +
                (o.sampling == verify::Sampling::sobol ? "scrambled Sobol" : "pseudo-random uniform") + ", seed " +
                std::to_string(o.base.seed) + ") over " + space + "; " + g(sum.seconds) + " s on " +
                std::to_string(o.base.threads) + " threads. A run fails a requirement when its exact robustness is "
                "below 0; a diverged run fails every requirement. Intervals: Clopper–Pearson 95 % (they assume "
                "independent draws; with Sobol points they are conservative).");
  rep.heading(1, "Failure probability per requirement");
  rep.table({"requirement", "formula", "failures / runs", "P(fail)", "95 % interval", "worst run: robustness"}, req_rows);
  rep.heading(1, "Metric percentiles (runs that did not diverge)");
  rep.table({"metric", "runs", "min", "5 %", "median", "95 %", "max"}, metric_rows);
  if (plots) {
    std::vector<std::string> notes;
    rep.heading(1, "Histograms");
    const auto histogram = [&](const std::string& file, const std::string& title, const std::string& xlabel,
                               std::vector<double> v, const std::string& caption) {
      v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
      if (v.size() < 2) return;
      std::sort(v.begin(), v.end());
      const int bins = std::clamp(int(std::sqrt(double(v.size()))), 5, 40);
      const double lo = v.front(), hi = v.back() > v.front() ? v.back() : v.front() + 1.0;
      std::vector<double> count(std::size_t(bins), 0.0);
      for (double x : v) count[std::size_t(std::min(bins - 1, int((x - lo) / (hi - lo) * bins)))] += 1.0;
      reports::Plot p;
      p.title = title;
      p.xlabel = xlabel;
      p.ylabel = "runs (count)";
      p.extra = "set yrange [0:*]\n";  // counts from 0, so bar heights compare
      reports::Series s;
      s.title = "runs per bin";
      s.style = "boxes fs solid 0.5";
      for (int b = 0; b < bins; ++b) {
        s.x.push_back(lo + (b + 0.5) * (hi - lo) / bins);
        s.y.push_back(count[std::size_t(b)]);
      }
      p.series.push_back(s);
      std::string err;
      if (reports::render_svg(p, out_dir + "/" + file, &err)) rep.image(file, caption);
      else notes.push_back(file + ": " + err);
    };
    for (std::size_t q = 0; q < nr; ++q) {
      std::vector<double> v;
      for (const auto& r : sum.runs)
        if (r.flown) v.push_back(r.robustness[q]);
      const std::string& name = o.base.requirements[q].name;
      histogram("hist_" + name + ".svg", name + " robustness over the runs", "robustness of " + name + " (SI units)", v,
                "Robustness of " + name + " over " + std::to_string(v.size()) +
                    " runs: the bars left of 0 are the failures (diverged runs, −∞, are not drawn)");
    }
    for (int c = 0; c < kChannelCount; ++c) {
      std::vector<double> v;
      for (const auto& r : sum.runs)
        if (r.flown && r.status == SimStatus::ok && r.metrics[std::size_t(c)].rmse) v.push_back(*r.metrics[std::size_t(c)].rmse);
      const bool angle = c == kChPhi || c == kChTheta || c == kChPsi;
      const std::string ch(kChannelNames[std::size_t(c)]);
      histogram("hist_rmse_" + ch + ".svg", ch + " RMSE over the runs", "RMSE of " + ch + (angle ? " (rad)" : " (m)"), v,
                "RMSE of " + ch + " over the runs that did not diverge: the spread the uncertainty causes");
    }
    // Robustness against each sampled parameter (issue 35), failures marked:
    // where in the space the requirement that fails most often fails. A
    // diverged run (robustness −∞) is drawn at the bottom of the range.
    if (nr > 0 && !o.base.space.empty()) {
      std::size_t q = 0;
      long most = -1;
      for (std::size_t r = 0; r < nr; ++r) {
        long fails = 0;
        for (const auto& run : sum.runs) fails += run.flown && !(run.robustness[r] >= 0.0);
        if (fails > most) most = fails, q = r;
      }
      const std::string& name = o.base.requirements[q].name;
      double lowest = 0.0, highest = 0.0;
      for (const auto& run : sum.runs)
        if (run.flown && std::isfinite(run.robustness[q])) {
          lowest = std::min(lowest, run.robustness[q]);
          highest = std::max(highest, run.robustness[q]);
        }
      const double floor_at = lowest - 0.05 * std::max(highest - lowest, 1e-9);
      rep.heading(1, "Robustness of " + name + " against each sampled parameter");
      for (std::size_t k = 0; k < o.base.space.size(); ++k) {
        const auto& d = o.base.space[k];
        reports::Plot p;
        p.title = name + " robustness against " + d.name();
        p.xlabel = d.name() + " (" + (d.unit().empty() ? std::string("-") : d.unit()) + ")";
        p.ylabel = "robustness of " + name + " (SI units)";
        reports::Series pass, fail, diverged, zero;
        pass.title = "holds (robustness ≥ 0)";
        pass.style = "points pt 7 ps 0.5";
        pass.color = "#1f77b4";
        fail.title = "fails (robustness < 0)";
        fail.style = "points pt 2 ps 0.9";
        fail.color = "#d62728";
        diverged.title = "diverged (−∞, drawn at the bottom)";
        diverged.style = "points pt 9 ps 0.9";
        diverged.color = "#d62728";
        for (const auto& run : sum.runs) {
          if (!run.flown) continue;
          const double rho = run.robustness[q];
          reports::Series& to = !std::isfinite(rho) && rho < 0 ? diverged : rho >= 0.0 ? pass : fail;
          to.x.push_back(run.x[k]);
          to.y.push_back(std::isfinite(rho) ? rho : floor_at);
        }
        zero.title = "robustness 0";
        zero.style = "lines dashtype 2";
        zero.color = "#000000";
        zero.x = {d.lower, d.upper};
        zero.y = {0.0, 0.0};
        for (reports::Series* s : {&pass, &fail, &diverged})
          if (!s->x.empty()) p.series.push_back(*s);
        if (p.series.empty()) continue;
        p.series.push_back(zero);
        const std::string file = "robustness_" + name + "_" + std::to_string(k) + ".svg";
        std::string err;
        if (reports::render_svg(p, out_dir + "/" + file, &err))
          rep.image(file, "Robustness of " + name + " of every run against " + d.name() +
                              ": blue dots hold, red crosses fail, red triangles diverged; the dashed line is 0");
        else
          notes.push_back(file + ": " + err);
      }
    }
    // The worst run of the first requirement, flown again and plotted.
    if (nr > 0 && reqs.begin().value()["worst_run"].is_number()) {
      const std::size_t w = reqs[o.base.requirements[0].name]["worst_run"].get<std::size_t>();
      ClosedLoopRecord rec;
      verify::FalsifyOptions fo = o.base;
      fo.scenario.sim.interrupt = nullptr;
      verify::record_at(fo, sum.runs[w].x, &rec);
      if (rec.size() >= 2) {
        const auto files = reports::plot_run(run_signals(rec, "worst run " + std::to_string(w)), out_dir + "/worst", &notes);
        rep.heading(1, "The worst run of " + o.base.requirements[0].name + " (run " + std::to_string(w) + ")");
        for (const auto& f : files) rep.image("worst/" + f, reports::figure_caption(f) + " — run " + std::to_string(w));
      }
    }
    if (!notes.empty()) rep.bullets(notes);
  }
  {
    // The worst runs of each requirement (up to 10), for a person to fly again.
    std::vector<std::vector<std::string>> rows;
    for (std::size_t q = 0; q < nr; ++q) {
      std::vector<std::size_t> idx;
      for (std::size_t i = 0; i < sum.runs.size(); ++i)
        if (sum.runs[i].flown) idx.push_back(i);
      std::stable_sort(idx.begin(), idx.end(),
                       [&](std::size_t a, std::size_t b) { return sum.runs[a].robustness[q] < sum.runs[b].robustness[q]; });
      for (std::size_t j = 0; j < std::min<std::size_t>(10, idx.size()); ++j) {
        const auto& r = sum.runs[idx[j]];
        std::string at;
        for (std::size_t k = 0; k < r.x.size(); ++k) at += (k ? ", " : "") + o.base.space[k].name() + " = " + g(r.x[k]);
        rows.push_back({o.base.requirements[q].name, std::to_string(idx[j]), g(r.robustness[q]),
                        r.status == SimStatus::ok ? "ok" : "diverged at " + g(r.diverged_at) + " s", at});
      }
    }
    rep.heading(1, "Worst runs per requirement");
    rep.table({"requirement", "run", "robustness", "status", "point"}, rows);
  }
  write_file_atomic(out_dir + "/report.md", rep.markdown());
  write_file_atomic(out_dir + "/index.html", rep.html());
  std::printf("%s: %ld runs flown%s\n", fc.name.c_str(), sum.flown, sum.partial() ? " (PARTIAL: interrupted)" : "");
  for (const auto& row : req_rows)
    std::printf("requirement %s: %s failures, P(fail) %s, 95 %% interval %s\n", row[0].c_str(), row[2].c_str(),
                row[3].c_str(), row[4].c_str());
  return kExitOk;
}

}  // namespace qcd::app
