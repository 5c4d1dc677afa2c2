// `qcd design CASE.yaml --out DIR` (issue 17): loads a design case, runs
// loop::design_loop (SPEC §12's rounds) and writes DIR/gains.yaml,
// DIR/certificate.json, DIR/falsification.json, DIR/design.json (SPEC §10),
// DIR/report.md and DIR/index.html. Ctrl-C keeps the best certified gains so
// far (or none), marked "partial".
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <optional>

#include <nlohmann/json.hpp>

#include "app/certificate_json.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/design_case.hpp"
#include "app/falsification_json.hpp"
#include "app/controller_file.hpp"
#include "app/interrupt.hpp"
#include "app/motor_lag_sweep.hpp"
#include "reports/closed_loop_plots.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string g(double v) { return std::isfinite(v) ? format_number(v, 4) : "—"; }

json per_channel(const std::array<double, kChannelCount>& v) {
  json j = json::object();
  for (int c = 0; c < kChannelCount; ++c)
    if (std::isfinite(v[std::size_t(c)])) j[std::string(kChannelNames[std::size_t(c)])] = v[std::size_t(c)];
  return j;
}

std::string gain_label(const loop::GainAtBound& a) {
  return std::string(design::kGainNames[std::size_t(a.gain)]) + "_" + std::string(kChannelNames[std::size_t(a.channel)]);
}

/// What a gain at a bound of the synthesis means for the certificate, in words.
std::string at_bound_note(const loop::GainAtBound& a) {
  if (a.lambda_floor)
    return "λ at the loop's floor (λ > 0): the energy form's k condition holds with any λ > 0, but the ultimate bound "
           "(βk + d⁺)/(βλ) of |s| grows as 1/λ and bounds nothing here, so none is stated";
  return std::string("at the ") + (a.upper ? "upper" : "lower") + " bound of the synthesis";
}

/// SPEC §12's falsification.json of the final round's search over P, with
/// each counterexample's trajectory written beside it (the entries of `qcd falsify`).
json falsification_json(const verify::CertificationSummary& cs, const std::string& out_dir) {
  const verify::FalsifySummary& fs_sum = cs.falsification;
  const verify::FalsifyOptions& fo = cs.falsification_options;
  json reqs = json::object();
  for (std::size_t r = 0; r < fs_sum.requirements.size(); ++r)
    reqs[fs_sum.requirements[r].name] = requirement_entry(fs_sum, fo, r, out_dir);
  return {{"requirements", reqs},
          {"simulations", fs_sum.simulations},
          {"jet_simulations", fs_sum.jet_simulations},
          {"termination", std::string(termination_name(fs_sum.termination))},
          {"partial", fs_sum.partial()},
          {"plant", plant_description(fo.scenario.plant)},
          {"seconds", fs_sum.seconds}};
}

}  // namespace

json design_json(const loop::DesignLoopSummary& sum, const loop::DesignLoopOptions& o, const std::string& case_path) {
  const bool write_gains = writes_gains(sum);
  const bool certified_round = has_final_certificate(sum);
  json rounds = json::array();
  for (const loop::DesignRound& r : sum.rounds) {
    json tilt = nullptr;
    if (r.tilt && r.tilt->is_valid())
      tilt = {{"a_max", r.tilt->a_max}, {"feasible", r.tilt->feasible()}, {"s_en_limit", num(r.tilt->s_en_limit)},
              {"binding", r.tilt->binding.empty() ? json(nullptr) : json(r.tilt->binding)}};
    rounds.push_back({{"d_plus", per_channel(r.d_plus_upper)},
                      {"d_plus_lower", per_channel(r.d_plus_lower)},
                      {"k_required", per_channel(r.k_required)},
                      {"tilt", tilt},
                      {"cost", r.synthesized ? json(r.cost_after) : json(nullptr)},
                      {"cost_before", r.synthesized ? json(r.cost_before) : json(nullptr)},
                      {"synthesis", r.synthesis_termination},
                      {"synthesis_stall", r.synthesis_stall.empty() ? json(nullptr) : json(r.synthesis_stall)},
                      {"certificate", r.verdict.empty() ? json(nullptr) : json(r.verdict)},
                      {"certified_fraction", r.verdict.empty() ? json(nullptr) : json(r.certified_fraction)},
                      {"counterexamples", r.counterexamples},
                      {"envelope_grown", r.grown},
                      {"diverged_runs", r.diverged}});
  }
  // The free gains that end at a bound of their synthesis (the bound, not the cost, chose them).
  json at_bounds = json::array();
  for (const loop::GainAtBound& a : loop::gains_at_bounds(sum))
    at_bounds.push_back({{"gain", gain_label(a)}, {"value", a.value}, {"bound", a.bound},
                         {"side", a.upper ? "upper" : "lower"}, {"note", at_bound_note(a)}});
  return {{"status", sum.status_text()},
                    {"binding", sum.achieved || sum.binding.empty() ? json(nullptr) : json(sum.binding)},
                    {"gains_at_bounds", at_bounds},
                    {"rounds", rounds},
                    {"gains", write_gains ? json("gains.yaml") : json(nullptr)},
                    {"gains_round", sum.final_round},
                    {"gains_certified", sum.final_certified},
                    {"certificate", certified_round ? json("certificate.json") : json(nullptr)},
                    {"falsification", certified_round ? json("falsification.json") : json(nullptr)},
                    {"form", o.form == loop::LoopForm::energy ? "energy" : "seed"},
                    {"margin", o.margin},
                    {"inputs_checked",
                     "U is the case's input box (bound.inputs), not derived from the gains: the falsification checks "
                     "it with X (the envelope requirement measures the inputs as applied and as commanded), and a run that "
                     "leaves U grows it"},
                    {"partial", sum.partial()},
                    {"inputs", {{"case", case_path}, {"max_rounds", o.max_rounds},
                                {"envelope_growth", o.envelope_growth}}},
                    // The only field that differs between two runs of the same case.
                    {"wall_seconds", sum.seconds}};
}

ControllerFile designed_controller_file(const loop::DesignLoopSummary& sum, const DesignCase& dc) {
  ControllerFile file;
  file.config = sum.final;
  file.dt_ctrl = dc.certify.simulation.sim.dt_ctrl;  // the period its certification and flights used
  if (has_final_certificate(sum)) {
    CertificateRecord r;
    const verify::ParamBox& box = sum.certification_options.paving.box;
    for (int j = 0; j < verify::kParamCount; ++j)
      if (box.upper[std::size_t(j)] > box.lower[std::size_t(j)])
        r.box.push_back({std::string(verify::kParamNames[std::size_t(j)]), box.lower[std::size_t(j)],
                         box.upper[std::size_t(j)]});
    r.verdict = sum.certification.verdict();
    r.covers = "SPEC §8's reaching inequalities of the sign law over the box, for a plant without motor lag "
               "(not the boundary-layer law with lag that flies: SPEC §13 is not yet proved)";
    file.certificate = r;
  }
  return file;
}

int run_design(const std::string& case_path, const std::string& out_dir) {
  const DesignCase dc = load_design_case(case_path);
  loop::DesignLoopOptions o = dc.options;
  ensure_output_dir(out_dir);  // after every input is read, before any work
  SigintScope sigint;  // the whole command, its figures included
  o.interrupt = &interrupt_flag();
  o.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  o.synthesis.progress = true;
  const loop::DesignLoopSummary sum = loop::design_loop(o);
  if (!sum.is_valid()) {
    std::fprintf(stderr, "qcd design: %s: %s\n", case_path.c_str(), sum.message.c_str());
    return kExitBadInput;
  }
  fs::create_directories(out_dir);

  // gains.yaml: the loop's gains — never presented as certified when they are not.
  const bool write_gains = writes_gains(sum);
  std::optional<ControllerFile> written;  // gains.yaml as read back
  if (write_gains) {
    std::string comment = "qcd design " + case_path + ": " + sum.status_text() +
                          (sum.partial() ? " PARTIAL (interrupted)" : "") + "; gains of round " +
                          std::to_string(sum.final_round) +
                          (sum.final_certified ? ", certified over P" : ", NOT certified over P");
    if (!sum.achieved && !sum.binding.empty()) comment += "\n" + sum.binding;
    const ControllerFile file = designed_controller_file(sum, dc);
    write_file_atomic(out_dir + "/gains.yaml", controller_file_yaml(file, comment));
    // The flights below fly the file as written, read back: what simulate, export and Python will fly.
    written = read_controller_file(out_dir + "/gains.yaml");
    std::string difference;
    if (!same_controller(file, *written, &difference))
      throw std::logic_error("qcd design: gains.yaml does not read back as written (" + difference + ")");
  }
  const bool certified_round = has_final_certificate(sum);
  if (certified_round) {
    write_file_atomic(out_dir + "/certificate.json",
                      certificate_json(sum.certification, sum.certification_options, case_path).dump(1) + "\n");
    write_file_atomic(out_dir + "/falsification.json", falsification_json(sum.certification, out_dir).dump(1) + "\n");
  }

  // Report: the verdict in one sentence first.
  reports::Document rep("Design — " + dc.name);
  std::string verdict = "Verdict: " + sum.status_text();
  if (sum.achieved)
    verdict += " in round " + std::to_string(sum.final_round) +
               ": the designed gains are certified on all of P and the falsification found no counterexample in " +
               std::to_string(sum.certification.falsification.simulations) + " simulations";
  else if (!sum.binding.empty())
    verdict += " — " + sum.binding;
  verdict += sum.partial() ? " (PARTIAL: interrupted; " +
                                 std::string(sum.final_certified ? "the best certified gains so far are written)"
                                                                 : "no certified gains, none written)")
                           : "";
  rep.paragraph(verdict + ".");

  // Before and after: the starting gains and the loop's, on the nominal
  // vehicle, on trajectory 1 (the case's) and the helix (SPEC §4, 50 s). Run
  // here so that the report says under its verdict how the designed gains fly
  // against the starting ones (certified gains may track worse).
  const bool flown = sum.final_round > 0 && !sum.partial();
  Case before = dc.certify.simulation, after = dc.certify.simulation;
  before.closed_loop->controller = sum.initial;
  after.closed_loop->controller = written ? written->config : sum.final;
  const auto helix = [](Case c) {
    c.closed_loop->trajectory = HelixTrajectory(1.0, 0.5, 0.1, 0.0);
    c.closed_loop->metrics = MetricOptions{};  // a helix's metrics (SPEC §7), not the step's regulation band
    c.sim.duration = 50.0;
    return c;
  };
  struct Flight {
    std::string name, prefix;
    ClosedLoopOutcome starting, designed;
  };
  std::vector<Flight> flights;
  const auto summed_rmse = [](const ClosedLoopOutcome& o) -> std::optional<double> {
    if (o.result.status != SimStatus::ok) return std::nullopt;
    double s = 0.0;
    for (const auto& m : o.metrics) s += m.rmse.value_or(0.0);
    return s;
  };
  if (flown) {
    flights.push_back({"trajectory 1", "t1", run_closed_loop_case(before), run_closed_loop_case(after)});
    flights.push_back({"helix", "helix", run_closed_loop_case(helix(before)), run_closed_loop_case(helix(after))});
    std::string s = "In flight on the nominal vehicle (summed RMSE over the six channels, designed against "
                    "starting gains):";
    for (std::size_t i = 0; i < flights.size(); ++i) {
      const auto b = summed_rmse(flights[i].starting), a = summed_rmse(flights[i].designed);
      s += std::string(i == 0 ? " " : "; ") + flights[i].name + " ";
      if (!a) s += "diverged with the designed gains";
      else if (!b) s += g(*a) + " (the starting gains diverged)";
      else
        s += g(*a) + " vs " + g(*b) + " (" + (*a <= *b ? "better by " : "worse by ") +
             g(100.0 * std::abs(*a - *b) / *b) + " %)";
    }
    rep.paragraph(s + ".");
  }
  // design.json (SPEC §12), with the flights' summaries (summary.json's form): `qcd simulate` of a case
  // flying gains.yaml on the same trajectory gives the designed ones bit for bit.
  json flights_doc = json::object();
  for (const Flight& f : flights)
    flights_doc[f.name] = {{"starting", summary_json(f.starting.result, metrics_json(f.starting.metrics))},
                           {"designed", summary_json(f.designed.result, metrics_json(f.designed.metrics))}};
  json doc = design_json(sum, o, case_path);
  doc["flights"] = flights.empty() ? json(nullptr) : flights_doc;
  write_file_atomic(out_dir + "/design.json", doc.dump(1) + "\n");

  rep.paragraph("Each round: d⁺ over P × X × U by interval branch-and-bound; synthesis with k ≥ (1 + margin)·d⁺/min β "
                "over P (" + std::string(o.form == loop::LoopForm::energy ? "energy form" : "seed form, with λ") +
                ") and, for x and y, k ≤ a_max; certification and falsification over P; a run that leaves X × U "
                "grows it. U is the case's input box, not derived from the gains: the falsification checks it (the "
                "envelope requirement measures the states and the inputs u_z, u_φ, u_θ, u_ψ both as applied and as "
                "commanded).");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> stalls;
  for (const loop::DesignRound& r : sum.rounds) {
    std::string dp, cx, grown;
    for (int c = 0; c < kChannelCount; ++c)
      if (std::isfinite(r.d_plus_upper[std::size_t(c)]))
        dp += (dp.empty() ? "" : ", ") + std::string(kChannelNames[std::size_t(c)]) + " " +
              g(r.d_plus_upper[std::size_t(c)]);
    for (const auto& n : r.counterexamples) cx += (cx.empty() ? "" : ", ") + n;
    if (!r.synthesis_stall.empty()) stalls.push_back("Round " + std::to_string(r.index) + ": " + r.synthesis_stall + ".");
    if (r.diverged > 0) cx += " (" + std::to_string(r.diverged) + " runs diverged)";
    for (const auto& s : r.grown) grown += (grown.empty() ? "" : "; ") + s;
    rows.push_back({std::to_string(r.index), dp,
                    r.synthesized ? g(r.cost_before) + " → " + g(r.cost_after) : "—",
                    r.verdict.empty() ? "—" : r.verdict + " (" + g(100.0 * r.certified_fraction) + " %)",
                    cx.empty() ? "none" : cx, grown.empty() ? "—" : grown});
  }
  rep.heading(1, "Rounds");
  rep.table({"round", "d⁺ upper (rad/s², m/s²)", "cost", "certificate (holds on % of P)", "counterexamples",
             "X × U grown"},
            rows);
  if (!stalls.empty()) rep.bullets(stalls);
  {
    // The rounds in figures, whatever the outcome (issue 35: a design not
    // achieved showed none): d⁺ of x and y and the k they require against
    // the tilt limit a_max, and the largest s_en at which d⁺ < a_max is proved.
    fs::create_directories(out_dir + "/figures");
    reports::Plot dp, se;
    dp.title = "d⁺ per channel and the k_x, k_y it requires against a_max, per round";
    dp.xlabel = "design round (count)";
    dp.ylabel = "d⁺, k, a_max (rad/s² or m/s²)";
    dp.logy = true;
    se.title = "s_en up to which d⁺ < a_max is proved, per round";
    se.xlabel = "design round (count)";
    se.ylabel = "s_en limit (dimensionless)";
    const char* colours[kChannelCount] = {"#9467bd", "#8c564b", "#e377c2", "#2ca02c", "#1f77b4", "#d62728"};
    reports::Series amax, limit;
    amax.title = "a_max (tilt limit)";
    amax.style = "linespoints pt 5 dashtype 2";
    amax.color = "#000000";
    limit.title = "s_en limit";
    limit.style = "linespoints pt 7";
    limit.color = "#2ca02c";
    for (int c = 0; c < kChannelCount; ++c) {
      reports::Series d, k;
      d.title = "d⁺_" + std::string(kChannelNames[std::size_t(c)]) + " (upper)";
      d.style = "linespoints pt 7";
      d.color = colours[c];
      k.title = "k_" + std::string(kChannelNames[std::size_t(c)]) + " required";
      k.style = "linespoints pt 6 dashtype 3";
      k.color = colours[c];
      for (const loop::DesignRound& r : sum.rounds) {
        if (std::isfinite(r.d_plus_upper[std::size_t(c)])) {
          d.x.push_back(r.index);
          d.y.push_back(r.d_plus_upper[std::size_t(c)]);
        }
        if (std::isfinite(r.k_required[std::size_t(c)])) {
          k.x.push_back(r.index);
          k.y.push_back(r.k_required[std::size_t(c)]);
        }
      }
      if (!d.x.empty()) dp.series.push_back(d);
      if (!k.x.empty() && (c == kChX || c == kChY)) dp.series.push_back(k);  // the gains a_max bounds
    }
    for (const loop::DesignRound& r : sum.rounds)
      if (r.tilt && r.tilt->is_valid()) {
        amax.x.push_back(r.index);
        amax.y.push_back(r.tilt->a_max);
        if (std::isfinite(r.tilt->s_en_limit)) {
          limit.x.push_back(r.index);
          limit.y.push_back(r.tilt->s_en_limit);
        }
      }
    if (!amax.x.empty()) dp.series.push_back(amax);
    if (!limit.x.empty()) {
      se.series.push_back(limit);
      {  // the s_en P asks for (its largest), to compare with
        reports::Series own;
        own.title = "the case's s_en (largest in P)";
        own.style = "lines dashtype 2";
        own.color = "#000000";
        own.x = {0.0, double(sum.rounds.size() + 1)};
        own.y.assign(2, dc.certify.options.box.upper[std::size_t(verify::kPSEn)]);
        se.series.push_back(own);
      }
    }
    const std::string extra = "set xtics 1\nset xrange [0:" + std::to_string(sum.rounds.size() + 1) + "]\n";
    dp.extra = extra;
    se.extra = extra + "set yrange [0:*]\n";
    std::string err;
    if (!dp.series.empty()) {
      if (reports::render_svg(dp, out_dir + "/figures/rounds_dplus.svg", &err))
        rep.image("figures/rounds_dplus.svg",
                  "d⁺ of each certified channel over P × X × U per round (solid, dots; log scale), and for x and y "
                  "the switching gain k = (1 + margin)·d⁺/min β it requires (dotted, circles) against the tilt "
                  "limit a_max (black, dashed, when x and y are certified): no gains can hold where d⁺ reaches a_max");
      else
        rep.paragraph("Plot not drawn: " + err);
    }
    if (!se.series.empty()) {
      if (reports::render_svg(se, out_dir + "/figures/rounds_sen_limit.svg", &err))
        rep.image("figures/rounds_sen_limit.svg",
                  "The largest external-disturbance scale s_en for which d⁺ < a_max is proved on x and y, per round "
                  "(green), against the case's s_en (black, dashed): the case's disturbances fit under the tilt "
                  "limit when its s_en is below the green points");
      else
        rep.paragraph("Plot not drawn: " + err);
    }
  }
  rep.heading(1, "Gains");
  std::vector<std::vector<std::string>> grows;
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelGains<double>& a = sum.initial.gains[std::size_t(c)];
    const ChannelGains<double>& b = sum.final.gains[std::size_t(c)];
    grows.push_back({std::string(kChannelNames[std::size_t(c)]), g(a.lambda) + " → " + g(b.lambda),
                     g(a.k) + " → " + g(b.k), g(a.kd) + " → " + g(b.kd), g(a.kp) + " → " + g(b.kp)});
  }
  rep.table({"channel", "λ", "k", "kd", "kp"}, grows);
  {
    const std::vector<loop::GainAtBound> at_bounds = loop::gains_at_bounds(sum);
    std::vector<std::string> lines;
    for (const loop::GainAtBound& a : at_bounds)
      lines.push_back(gain_label(a) + " = " + g(a.value) + ": " + at_bound_note(a) + " (" + g(a.bound) + ").");
    if (lines.empty() && sum.final_round > 0)
      rep.paragraph("No free gain ends at a bound of the synthesis of round " + std::to_string(sum.final_round) + ".");
    if (!lines.empty()) {
      rep.paragraph("Free gains at a bound of the synthesis of round " + std::to_string(sum.final_round) +
                    " (the bound, not the cost, set them):");
      rep.bullets(lines);
    }
  }
  if (certified_round) {
    rep.heading(1, "Final paving");
    const verify::Certificate& cert = sum.certification.certificate;
    rep.paragraph("The certificate of round " + std::to_string(sum.final_round) + " over P: " +
                  std::to_string(cert.boxes.size()) + (cert.boxes.size() == 1 ? " leaf, " : " leaves, ") +
                  sum.certification.verdict() + ".");
    std::vector<std::string> notes;
    fs::create_directories(out_dir + "/figures");
    for (const auto& f : paving_plots(cert, sum.certification_options.paving.box, out_dir + "/figures", -1, "final_",
                                      &notes))
      rep.image("figures/" + f, "the final paving projected on two of P's parameters: each cell coloured by the "
                                "share of its volume, over the other parameters, on which the selected forms hold "
                                "(red 0, green 1; the colour bar)");
    for (const auto& n : notes) rep.paragraph("Plot not drawn: " + n);
  }
  if (flown) {
    rep.heading(1, "Starting and designed gains in flight (nominal vehicle)");
    std::vector<std::string> notes;
    std::vector<std::vector<std::string>> rmse_rows;
    const auto summed = [&](const ClosedLoopOutcome& o) {
      const auto s = summed_rmse(o);
      return s ? g(*s) : std::string("diverged");
    };
    for (const Flight& f : flights) {
      rmse_rows.push_back({f.name, summed(f.starting), summed(f.designed)});
      // The reference from the trajectory on the whole horizon (not from a run that may have diverged).
      const Case flown_case = f.prefix == "helix" ? helix(before) : before;
      const reports::RunSignals reference =
          reports::sampled_reference(flown_case.sim.duration, 2001, [&](double t) {
            const Reference r = qcd::evaluate(flown_case.closed_loop->trajectory, t);
            return std::array<double, 3>{r.pos(2), r.pos(0), r.pos(1)};
          });
      const auto files = reports::plot_comparison({run_signals(f.starting.record, "starting gains"),
                                                   run_signals(f.designed.record, "designed gains")},
                                                  out_dir + "/figures", f.prefix, f.name, &notes, &reference);
      for (const auto& file : files)
        rep.image("figures/" + file, f.name + ", starting and designed gains. " + reports::figure_caption(file) + ".");
    }
    rep.table({"run", "summed RMSE, starting gains (m + rad)", "designed gains"}, rmse_rows);
    for (const auto& n : notes) rep.paragraph("Plots: " + n + ".");
    // The motor-lag sweep of SPEC §2 for both gain sets.
    std::vector<LagSweepGroup> groups(2);
    groups[0].name = "trajectory 1";
    groups[0].note = "The case's trajectory and disturbances on the nominal vehicle.";
    groups[0].cases = {{"starting", before}, {"designed", after}};
    groups[1].name = "helix";
    groups[1].note = "The helix (50 s) with the case's disturbances on the nominal vehicle.";
    groups[1].cases = {{"starting", helix(before)}, {"designed", helix(after)}};
    const LagSweep sweep = run_motor_lag_sweep(groups, kMotorLagGrid, 2);
    std::vector<std::string> lag_notes;
    report_motor_lag_sweep(sweep, out_dir, true, &rep, &lag_notes, "with the starting and the designed gains");
    for (const auto& n : lag_notes) rep.paragraph(n);
  }
  {
    // Only the files this run wrote (issue 35: a design not achieved listed
    // certificate.json and falsification.json that were not written).
    std::string files = "design.json (SPEC §12)";
    if (write_gains) files += ", gains.yaml";
    if (certified_round) files += ", certificate.json and falsification.json of the final round";
    rep.paragraph("Files: " + files + ". Command: qcd design " + case_path + " --out " + out_dir + ".");
  }
  rep.navigation(reports::report_navigation(out_dir));
  write_file_atomic(out_dir + "/report.md", rep.markdown());
  write_file_atomic(out_dir + "/index.html", rep.html());
  std::printf("%s", sum.brief_report().c_str());
  return kExitOk;
}

}  // namespace qcd::app
