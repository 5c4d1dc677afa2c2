// `qcd certify CASE.yaml --out DIR` (issue 8): paves the case's parameter box
// with SPEC §8's inequalities, finds the robustness margins by bisection,
// simulates corners, low-discrepancy points and witnesses, and writes
// DIR/certificate.json (SPEC §10), DIR/report.md and DIR/index.html.
// Ctrl-C keeps what it has, marked "partial".
#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "app/certify_case.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/interrupt.hpp"
#include "app/csv.hpp"
#include "core/parallel.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;
using namespace qcd::verify;

std::atomic<bool>& g_interrupt = interrupt_flag();

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json point_json(const ParamPoint& p, const ParamBox& root) {
  json j = json::object();
  for (int k = 0; k < kParamCount; ++k)
    if (root.upper[k] > root.lower[k]) j[std::string(kParamNames[k])] = p[k];
  return j;
}

std::string g(double v) { return format_number(v, 6); }

struct MarginSet {
  MarginResult all;
  std::vector<std::pair<int, MarginResult>> per_parameter;
};

struct FalsificationRun {
  std::string source;  // "corner", "sobol", "witness"
  ParamPoint point;
  bool diverged = false;
  double diverged_at = 0.0;
  std::string diverged_reason;
  double rmse = 0.0;        // position error norm, RMS over the run (m)
  double late_max = 0.0;    // max position error norm over the second half (m)
  double max_tilt = 0.0;    // max |φ|, |θ| (rad)
  // The first time a state left the envelope X that d⁺ (and so the
  // certificate) assumes, for the states whose envelope is a range.
  double left_envelope_at = std::nan("");
  std::string left_state;
};

FalsificationRun simulate_point(const CertifyCase& cc, const ParamPoint& p, const std::string& source) {
  Case c = cc.simulation;
  for (int j = 0; j < kParamCount; ++j) {
    const Param q = verify::kBoxParams[std::size_t(j)];
    set_vehicle_value(&c.vehicle, q, p[j]);
    set_disturbance_value(&c.closed_loop->disturbances, q, p[j]);
  }
  refresh_plus_layout(&c.vehicle);
  FalsificationRun r;
  r.source = source;
  r.point = p;
  const ClosedLoopOutcome out = run_closed_loop_case(c);
  r.diverged = out.result.status != SimStatus::ok;
  r.diverged_at = out.result.diverged_at;
  r.diverged_reason = out.result.reason;
  const std::size_t n = out.record.size();
  double sum = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    double e2 = 0.0;
    for (int ch : {kChX, kChY, kChZ}) e2 += out.record.err[ch][k] * out.record.err[ch][k];
    sum += e2;
    if (out.record.t[k] >= 0.5 * c.sim.duration) r.late_max = std::max(r.late_max, std::sqrt(e2));
    r.max_tilt = std::max({r.max_tilt, std::abs(out.record.state[k](kPhi)), std::abs(out.record.state[k](kTheta))});
    if (std::isnan(r.left_envelope_at))
      for (int st = 0; st < kStateSize; ++st) {
        const double lo = cc.options.envelope.lower[state_var(st)], hi = cc.options.envelope.upper[state_var(st)];
        const double v = out.record.state[k](st);
        if (lo < hi && (v < lo || v > hi)) {
          r.left_envelope_at = out.record.t[k];
          r.left_state = std::string(kVarNames[state_var(st)]);
          break;
        }
      }
  }
  r.rmse = n ? std::sqrt(sum / double(n)) : 0.0;
  return r;
}

std::string box_range_text(const ParamBox& b, const ParamBox& root) {
  std::string s;
  for (int k = 0; k < kParamCount; ++k) {
    if (!(root.upper[k] > root.lower[k]) && !(b.upper[k] > b.lower[k])) continue;
    s += (s.empty() ? "" : ", ") + std::string(kParamNames[k]) +
         (b.lower[k] == b.upper[k] ? " = " + g(b.lower[k]) : " ∈ [" + g(b.lower[k]) + ", " + g(b.upper[k]) + "]") +
         (kParamUnits[k].empty() ? "" : " " + std::string(kParamUnits[k]));
  }
  return s.empty() ? "the nominal point" : s;
}

/// 2-D projections of the paving, boxes as rectangles coloured by label.
/// `form`: kFormSeed or kFormEnergy colours by that form's labels, −1 by the
/// selected forms together; `tag` names the files.
std::vector<std::string> paving_plots(const Certificate& cert, const ParamBox& root, const std::string& dir, int form,
                                      const std::string& tag, std::vector<std::string>* notes) {
  auto label_of = [&](const CertBox& b) { return form < 0 ? b.label : b.form_label[std::size_t(form)]; };
  std::vector<int> free;
  for (int k = 0; k < kParamCount; ++k)
    if (root.upper[k] > root.lower[k]) free.push_back(k);
  std::vector<std::pair<int, int>> pairs;
  if (free.size() == 1) pairs.push_back({free[0], -1});
  for (std::size_t a = 0; a < free.size() && pairs.size() < 3; ++a)
    for (std::size_t b = a + 1; b < free.size() && pairs.size() < 3; ++b) pairs.push_back({free[a], free[b]});
  std::vector<std::string> files;
  for (auto [px, py] : pairs) {
    reports::Plot plot;
    const std::string xn(kParamNames[px]), yn = py >= 0 ? std::string(kParamNames[py]) : std::string("(none)");
    plot.title = (form < 0 ? std::string("paving") : std::string(kFormNames[form]) + " form") + " projected on (" + xn +
                 ", " + yn + "): green holds, red violated, grey undecided";
    plot.xlabel = xn;
    plot.ylabel = yn;
    std::ostringstream ex;
    ex.precision(17);
    int id = 1;
    // Leaves with the same projected rectangle are drawn once, with the worst
    // label among them (violated, then undecided, then holds); rectangles are
    // drawn holds first, then undecided, then violated, so the projection
    // shows the worst label wherever rectangles overlap.
    auto rank = [](Label l) { return l == Label::violated ? 2 : l == Label::undecided ? 1 : l == Label::holds ? 0 : -1; };
    std::map<std::array<double, 4>, Label> rects;
    for (const CertBox& b : cert.boxes) {
      const std::array<double, 4> r = {b.box.lower[px], b.box.upper[px], py >= 0 ? b.box.lower[py] : 0.0,
                                       py >= 0 ? b.box.upper[py] : 1.0};
      const auto [it, inserted] = rects.emplace(r, label_of(b));
      if (!inserted && rank(label_of(b)) > rank(it->second)) it->second = label_of(b);
    }
    for (Label order : {Label::infeasible, Label::holds, Label::undecided, Label::violated}) {
      for (const auto& [r, l] : rects) {
        if (l != order) continue;
        const char* color = l == Label::holds        ? "#2ca02c"
                            : l == Label::violated   ? "#d62728"
                            : l == Label::infeasible ? "#ffffff"
                                                     : "#999999";
        ex << "set object " << id++ << " rectangle from " << r[0] << "," << r[2] << " to " << r[1] << "," << r[3]
           << " fc rgb '" << color << "' fs solid 0.6 border rgb '#333333'\n";
      }
    }
    const double ylo = py >= 0 ? root.lower[py] : 0.0, yhi = py >= 0 ? root.upper[py] : 1.0;
    ex << "set xrange [" << root.lower[px] << ":" << root.upper[px] << "]\nset yrange [" << ylo << ":" << yhi << "]\n";
    plot.extra = ex.str();
    reports::Series frame;
    frame.title = "box P";
    frame.x = {root.lower[px], root.upper[px], root.upper[px], root.lower[px], root.lower[px]};
    frame.y = {ylo, ylo, yhi, yhi, ylo};
    frame.color = "#000000";
    plot.series.push_back(frame);
    const std::string file =
        "paving_" + tag + xn + "_" + (py >= 0 ? std::string(kParamNames[py]) : std::string("line")) + ".svg";
    std::string err;
    if (reports::render_svg(plot, (fs::path(dir) / file).string(), &err)) files.push_back(file);
    else notes->push_back(file + ": " + err);
  }
  return files;
}

}  // namespace

int run_certify(const std::string& case_path, const std::string& out_dir) {
  CertifyCase cc = load_certify_case(case_path);
  CertifyOptions& o = cc.options;
  std::optional<SigintScope> sigint(std::in_place);
  o.interrupt = &g_interrupt;
  o.progress = [](const CertifyProgress& p) {
    std::fprintf(stderr, "certify: %ld boxes, volume holds %.4f violated %.4f undecided %.4f, %.1f s\n", p.boxes,
                 p.holds, p.violated, p.undecided, p.seconds);
  };
  std::fprintf(stderr, "certify: paving %s\n", box_range_text(o.box, o.box).c_str());
  DplusCache cache;  // d⁺ sub-results shared by the paving, the nominal point and the margins
  const Certificate cert = certify(o, &cache);
  if (cert.boxes.empty()) {
    sigint.reset();
    std::fprintf(stderr, "qcd certify: %s\n", cert.message.c_str());
    return 1;
  }
  // Nominal point: the checks, d⁺ and ultimate bounds at p̂.
  // The brackets are refined to the bound's relative gap (not just decided),
  // for the side-by-side with the seed's Table 5.
  const ParamPoint nominal = o.nominal();
  const ParamBox nominal_box = scaled_box(nominal, {}, 0.0);
  const CertBox at_nominal = check_box(o, nominal_box, std::vector<std::array<bool, 2>>(o.channels.size(), {false, false}),
                                       cache, DplusMode::tight);

  // Margins: for the selected inequalities together and, when both are
  // selected, for each form alone.
  std::vector<std::pair<std::string, MarginSet>> margins;
  if (cc.margins && !cc.margin_parameters.empty()) {
    std::vector<std::pair<std::string, CertifyOptions>> sets{{"selected", o}};
    if (o.seed_form && o.energy_form) {
      CertifyOptions s = o, e = o;
      s.energy_form = false;
      e.seed_form = false;
      sets.push_back({"seed", s});
      sets.push_back({"energy", e});
    }
    for (auto& [name, opt] : sets) {
      if (g_interrupt.load()) break;
      opt.progress = nullptr;
      MarginSet m;
      std::fprintf(stderr, "certify: margin (%s inequalities), all parameters together\n", name.c_str());
      m.all = certify_margin(opt, cc.margin_parameters, cc.margin_max, cc.margin_tolerance, &cache);
      if (cc.margin_parameters.size() > 1)
        for (int j : cc.margin_parameters) {
          if (g_interrupt.load()) break;
          std::fprintf(stderr, "certify: margin (%s inequalities), %s alone\n", name.c_str(),
                       std::string(kParamNames[j]).c_str());
          m.per_parameter.push_back({j, certify_margin(opt, {j}, cc.margin_max, cc.margin_tolerance, &cache)});
        }
      else
        m.per_parameter.push_back({cc.margin_parameters[0], m.all});
      margins.push_back({name, m});
    }
  }

  // Falsification: corners, Sobol points, witnesses (at most 8).
  std::vector<FalsificationRun> runs;
  if (cc.falsification_points > 0 || !cc.margin_parameters.empty()) {
    std::vector<std::pair<std::string, ParamPoint>> pts;
    const auto fp = falsification_points(o.box, cc.falsification_points, cc.falsification_seed);
    int free = 0;
    for (int k = 0; k < kParamCount; ++k) free += o.box.upper[k] > o.box.lower[k];
    const std::size_t corners = free <= 10 ? (std::size_t(1) << free) : 0;
    for (std::size_t i = 0; i < fp.size(); ++i) pts.push_back({i < corners ? "corner" : "sobol", fp[i]});
    int witnesses = 0;
    for (const CertBox& b : cert.boxes)
      for (const Witness& w : b.witnesses)
        if (witnesses < 8 && (w.form == kFormEnergy || !o.energy_form)) {
          pts.push_back({"witness (" + std::string(kChannelNames[w.channel]) + " " + w.inequality + ")", w.point});
          ++witnesses;
        }
    // Worker threads take the points in order; each run lands at its own
    // index, so the runs (and the certificate) do not depend on the thread
    // count. No Ipopt here: the closed loop is thread-safe (qcd reproduce).
    std::vector<std::optional<FalsificationRun>> slots(pts.size());
    std::mutex io;
    std::size_t finished = 0;
    parallel_for(int(pts.size()), std::max(1, cc.falsification_threads), [&](int k) {
      const std::size_t i = std::size_t(k);
      if (g_interrupt.load()) return;
      FalsificationRun r = simulate_point(cc, pts[i].second, pts[i].first);
      std::lock_guard<std::mutex> lock(io);
      slots[i] = std::move(r);
      std::fprintf(stderr, "certify: falsification run %zu/%zu done (%s)\n", ++finished, pts.size(),
                   pts[i].first.c_str());
    });
    for (auto& r : slots)
      if (r) runs.push_back(std::move(*r));
  }
  sigint.reset();
  const bool partial = cert.partial || g_interrupt.load();

  // certificate.json
  json channels = json::object();
  for (const ChannelCheck& c : at_nominal.channels) {
    const CertGains& gn = o.gains[c.channel];
    const double beta = channel_beta(c.channel, nominal);
    channels[std::string(kChannelNames[c.channel])] = {
        {"lambda", gn.lambda},
        {"k", gn.k},
        {"kd", gn.kd},
        {"beta_nominal", beta},
        {"seed_lambda_bound", 1.0 / (beta * gn.kd)},
        {"dplus_nominal", {{"lower", num(c.dplus_lower)}, {"upper", num(c.dplus_upper)}}},
        {"k_bound_nominal", {{"lower", num(c.dplus_lower / beta)}, {"upper", num(c.dplus_upper / beta)}}},
        {"seed_form_nominal", label_name(c.lambda.label == Label::violated || c.k.label == Label::violated
                                             ? Label::violated
                                             : c.lambda.label == Label::holds && c.k.label == Label::holds
                                                   ? Label::holds
                                                   : Label::undecided)},
        {"energy_form_nominal", label_name(gn.lambda > 0.0 ? c.k.label : Label::violated)},
        {"ultimate_bound_nominal", num(c.ultimate_bound)}};
  }
  json boxes = json::array();
  for (const CertBox& b : cert.boxes) {
    json j = {{"lower", point_json(b.box.lower, o.box)},
              {"upper", point_json(b.box.upper, o.box)},
              {"label", label_name(b.label)},
              {"seed", label_name(b.form_label[0])},
              {"energy", label_name(b.form_label[1])},
              {"wholly_violated", b.wholly_violated}};
    if (!b.witnesses.empty()) {
      const Witness& w = b.witnesses.front();
      j["witness"] = {{"point", point_json(w.point, o.box)}, {"channel", kChannelNames[w.channel]},
                      {"inequality", w.inequality}, {"form", kFormNames[w.form]}, {"lhs", w.lhs}, {"rhs", w.rhs}};
    }
    boxes.push_back(j);
  }
  json margin = json::object();
  for (const auto& [name, m] : margins) {
    json per = json::object();
    for (const auto& [j, r] : m.per_parameter) per[std::string(kParamNames[j])] = r.delta;
    json entry = {{"all", m.all.delta}, {"per_parameter", per}, {"saturated", m.all.saturated}};
    if (name == "selected") {
      margin["all"] = m.all.delta;
      margin["per_parameter"] = per;
      margin["saturated_at_max"] = m.all.saturated;
    } else {
      margin[name] = entry;
    }
  }
  margin["tolerance"] = cc.margin_tolerance;
  margin["max"] = cc.margin_max;
  json fals = json::array();
  for (const auto& r : runs)
    fals.push_back({{"source", r.source}, {"point", point_json(r.point, o.box)}, {"diverged", r.diverged},
                    {"diverged_at", r.diverged ? json(r.diverged_at) : json(nullptr)},
                    {"diverged_reason", r.diverged ? json(r.diverged_reason) : json(nullptr)},
                    // a diverged run's metrics are not results (SPEC §10)
                    {"position_rmse", r.diverged ? json(nullptr) : json(r.rmse)},
                    {"late_max_position_error", r.diverged ? json(nullptr) : json(r.late_max)},
                    {"max_tilt", r.diverged ? json(nullptr) : json(r.max_tilt)},
                    {"left_envelope_at", num(r.left_envelope_at)},
                    {"left_envelope_state", r.left_state.empty() ? json(nullptr) : json(r.left_state)}});
  // SPEC §8: the certificate is about the closed loop only while the states
  // stay in X; a `holds` whose envelope a simulated run left says so.
  std::size_t runs_leaving = 0;
  for (const auto& r : runs) runs_leaving += !std::isnan(r.left_envelope_at);
  const auto verdict_text = [&](Label l) {
    return std::string(label_name(l)) + (l == Label::holds && runs_leaving > 0 ? ", envelope violated" : "");
  };
  json doc = {{"verdict", verdict_text(cert.verdict)},
              {"verdict_by_form", {{"seed", verdict_text(cert.form_verdict[0])}, {"energy", verdict_text(cert.form_verdict[1])}}},
              {"envelope", {{"falsification_runs", runs.size()}, {"runs_leaving", runs_leaving}}},
              {"channels", channels},
              {"boxes", boxes},
              {"margin", margin},
              {"volume", {{"holds", cert.volume[2][0]}, {"violated", cert.volume[2][1]}, {"undecided", cert.volume[2][2]},
                          {"unresolved", cert.volume_unresolved},
                          {"infeasible_fraction_of_box", cert.volume_infeasible}}},
              {"volume_by_form",
               {{"seed", {{"holds", cert.volume[0][0]}, {"violated", cert.volume[0][1]}, {"undecided", cert.volume[0][2]}}},
                {"energy",
                 {{"holds", cert.volume[1][0]}, {"violated", cert.volume[1][1]}, {"undecided", cert.volume[1][2]}}}}},
              {"falsification", fals},
              {"partial", partial},
              {"inputs", {{"case", case_path}, {"box_lower", point_json(o.box.lower, o.box)},
                          {"box_upper", point_json(o.box.upper, o.box)}, {"width_limit", o.width_limit},
                          {"max_boxes", o.max_boxes}, {"time_limit", o.time_limit},
                          {"bound_relative_gap", o.bound.relative_gap}, {"bound_max_boxes", o.bound.max_boxes},
                          {"inequalities", json::array({o.seed_form ? "seed" : "", o.energy_form ? "energy" : ""})}}},
              {"stats", {{"boxes_examined", cert.boxes_examined}, {"leaves", cert.boxes.size()},
                         {"bound_calls", cert.bound_calls}, {"bound_entries", cert.bound_entries},
                         {"bound_boxes", cert.bound_boxes}, {"stopped_by", cert.message}}},
              {"versions", {{"qcd", version_text()}}},
              // The only field that differs between two runs of the same case
              // (the paving is deterministic: width limit and box budgets).
              {"wall_seconds", cert.seconds}};

  // Report
  fs::create_directories(out_dir);
  std::vector<std::string> notes;
  // Projections per form when both are selected (a form with one label on
  // every leaf gets a sentence instead of a plot); the combined labels when
  // nothing else was drawn.
  std::vector<std::string> plots;
  if (o.seed_form && o.energy_form) {
    for (int f = 0; f < kFormCount; ++f) {
      bool uniform = true;
      for (const CertBox& b : cert.boxes) uniform = uniform && b.form_label[std::size_t(f)] == cert.boxes.front().form_label[std::size_t(f)];
      if (uniform && !cert.boxes.empty()) {
        notes.push_back(std::string(kFormNames[f]) + " form: every leaf is " +
                        std::string(label_name(cert.boxes.front().form_label[std::size_t(f)])) + ", no projection drawn");
        continue;
      }
      for (const auto& file : paving_plots(cert, o.box, out_dir, f, std::string(kFormNames[f]) + "_", &notes))
        plots.push_back(file);
    }
  }
  if (plots.empty()) plots = paving_plots(cert, o.box, out_dir, -1, "", &notes);
  reports::Document rep("Certificate — " + cc.name);
  // The verdict in one sentence, with both sides of every inequality that
  // fails at the nominal point (or at the paving's first witnesses).
  auto pct = [](double v) { return format_number(100.0 * v, 3) + " %"; };
  std::vector<std::string> reasons;
  for (const ChannelCheck& c : at_nominal.channels) {
    const CertGains& gn = o.gains[c.channel];
    const double beta = channel_beta(c.channel, nominal);
    const std::string ch(kChannelNames[c.channel]);
    const bool unit_beta = beta == 1.0;
    if (o.seed_form && c.lambda.label == Label::violated) {
      const bool everywhere = gn.lambda <= (Interval(1.0) / (channel_beta(c.channel, o.box) * Interval(gn.kd))).lower();
      reasons.push_back("λ_" + ch + " = " + g(gn.lambda) + " ≤ " + (unit_beta ? "1/kd_" : "1/(β kd)_") + ch + " = " +
                        g(1.0 / (beta * gn.kd)) + (everywhere ? " (seed form, on all of P)" : " (seed form)"));
    }
    if (c.k.label == Label::violated)
      reasons.push_back("k_" + ch + " = " + g(gn.k) + " < " + (unit_beta ? "d⁺_" + ch : "d⁺_" + ch + "/β_" + ch) +
                        " = " + g(c.dplus_lower / beta));
  }
  std::string where = "at the nominal point (" + box_range_text(nominal_box, o.box) + ")";
  if (reasons.empty() && cert.verdict == Label::violated) {
    where = "at witnesses in P";
    for (const CertBox& b : cert.boxes)
      for (const Witness& w : b.witnesses)
        if (reasons.size() < 3 && ((w.form == kFormSeed && o.seed_form) || (w.form == kFormEnergy && o.energy_form)))
          reasons.push_back(w.inequality + "_" + std::string(kChannelNames[w.channel]) + ": " + g(w.lhs) + " ≤ " +
                            g(w.rhs) + " at " + box_range_text(ParamBox{w.point, w.point}, o.box));
  }
  std::ostringstream verdict;
  verdict << "Verdict: " << verdict_text(cert.verdict);
  if (cert.verdict == Label::holds) {
    verdict << " — every selected inequality is proved by interval arithmetic on all of P";
    if (runs_leaving > 0)
      verdict << ", but " << runs_leaving << " of " << runs.size()
              << " simulated runs leave the state envelope X that d⁺ assumes, so the proof does not cover them";
  } else if (!reasons.empty()) {
    verdict << " — " << where << " ";
    for (std::size_t i = 0; i < reasons.size(); ++i)
      verdict << (i == 0 ? "" : i + 1 == reasons.size() ? " and " : ", ") << reasons[i];
  }
  verdict << "; over P (" << box_range_text(o.box, o.box) << ") ";
  if (o.seed_form)
    verdict << "the seed form holds on " << pct(cert.volume[0][0]) << " of the volume, is violated on "
            << pct(cert.volume[0][1]) << " and undecided on " << pct(cert.volume[0][2]) << (o.energy_form ? ", " : "");
  if (o.energy_form)
    verdict << "the energy form holds on " << pct(cert.volume[1][0]) << ", is violated on " << pct(cert.volume[1][1])
            << " and undecided on " << pct(cert.volume[1][2]);
  verdict << (partial ? " (PARTIAL: stopped before the paving finished)" : "") << ".";
  rep.paragraph(verdict.str());
  for (const auto& [name, m] : margins) {
    std::string s = "Margin (" + name + " inequalities): " +
                    (m.all.delta > 0.0 ? "certified for " + box_range_text(m.all.box, o.box) : std::string("none: the nominal point is not certified")) +
                    " (δ = " + g(m.all.delta) + (m.all.saturated ? ", the largest δ tried" : "") + ").";
    rep.paragraph(s);
  }
  rep.heading(2, "Per channel at the nominal point");
  {
    std::vector<std::vector<std::string>> rows;
    for (const ChannelCheck& c : at_nominal.channels) {
      const CertGains& gn = o.gains[c.channel];
      const double beta = channel_beta(c.channel, nominal);
      rows.push_back({std::string(kChannelNames[c.channel]), g(gn.lambda), g(1.0 / (beta * gn.kd)),
                      std::string(label_name(c.lambda.label)), g(gn.k), "[" + g(c.dplus_lower / beta) + ", " + g(c.dplus_upper / beta) + "]",
                      std::string(label_name(c.k.label)), g(c.ultimate_bound)});
    }
    rep.table({"channel", "λ", "1/(β kd)", "seed λ form", "k", "d⁺/β", "k form (seed k, energy)", "|s| ultimate bound"}, rows);
  }
  rep.paragraph("The energy form (V = ½ kd β λ s² + ½ ṡ²) needs only k > d⁺/β with λ > 0; the seed's λ condition is "
                "not needed for it. The seed's closed loop s̈ = −c s − K sign(ṡ) is an oscillator with Coulomb friction: "
                "it stops anywhere in |s| ≤ (βk + d⁺)/(βλ) (last column), so s need not reach 0; the seed's proof "
                "(V = ½s² + ½ṡ²) does not see this (SPEC §8).");
  if (!margins.empty()) {
    rep.heading(2, "Margins (bisection, tolerance " + g(cc.margin_tolerance) + ")");
    std::vector<std::vector<std::string>> rows;
    for (const auto& [name, m] : margins) {
      rows.push_back({name, "all together", g(m.all.delta), box_range_text(m.all.box, o.box)});
      for (const auto& [j, r] : m.per_parameter)
        rows.push_back({name, std::string(kParamNames[j]), g(r.delta) + (r.saturated ? " (max)" : ""), box_range_text(r.box, o.box)});
    }
    rep.table({"inequalities", "parameters", "δ", "certified box"}, rows);
  }
  rep.heading(2, "Paving");
  rep.paragraph(std::to_string(cert.boxes.size()) + " leaves, " + std::to_string(cert.boxes_examined) +
                " boxes examined, " + std::to_string(cert.bound_calls) + " d⁺ computations, " + g(cert.seconds) +
                " s; width limit " + g(o.width_limit) + " of P per dimension.");
  for (const auto& f : plots) rep.image(f, "2-D projection of the paving (" + f + ")");
  for (const auto& n : notes) rep.paragraph("Projection: " + n + ".");
  rep.heading(2, "Witnesses");
  {
    std::vector<std::vector<std::string>> rows;
    for (const CertBox& b : cert.boxes)
      for (const Witness& w : b.witnesses) {
        if (rows.size() >= 40) break;
        rows.push_back({std::string(kFormNames[w.form]), std::string(kChannelNames[w.channel]), w.inequality,
                        box_range_text(ParamBox{w.point, w.point}, o.box), g(w.lhs), g(w.rhs)});
      }
    if (rows.empty()) rep.paragraph("No violated inequality was found.");
    else rep.table({"form", "channel", "inequality", "point", "left side (λ or kβ)", "right side (1/(βkd) or |d|)"}, rows);
  }
  rep.heading(2, "Falsification (closed-loop simulations under the case's disturbances)");
  rep.paragraph("The inequalities above are about the Euler channel model with its inputs as applied (SPEC section 8: no "
                "actuator lag enters d+). These simulations fly the case's plant: " +
                plant_description(cc.simulation.vehicle) + ".");
  {
    std::vector<std::vector<std::string>> rows;
    std::size_t worst = 0, outside = 0;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const auto& r = runs[i];
      if (!runs[worst].diverged && (r.diverged || r.rmse > runs[worst].rmse)) worst = i;
      const bool left = !std::isnan(r.left_envelope_at);
      outside += left;
      const std::string none = "— (diverged)";
      rows.push_back({r.source, box_range_text(ParamBox{r.point, r.point}, o.box),
                      r.diverged ? "diverged at " + g(r.diverged_at) + " s (" + r.diverged_reason + ")" : "ok",
                      r.diverged ? none : g(r.rmse), r.diverged ? none : g(r.late_max), r.diverged ? none : g(r.max_tilt),
                      left ? r.left_state + " at " + g(r.left_envelope_at) + " s" : std::string("no")});
    }
    if (!runs.empty())
      rep.paragraph(std::string(runs[worst].diverged ? "Worst run found: diverged at " + g(runs[worst].diverged_at) + " s (" +
                                                           runs[worst].diverged_reason + ")"
                                                     : "Worst tracking error found: position RMSE " + g(runs[worst].rmse) + " m") +
                    " at " + box_range_text(ParamBox{runs[worst].point, runs[worst].point}, o.box) + " (" + runs[worst].source +
                    "). " + std::to_string(outside) + " of " + std::to_string(runs.size()) +
                    " runs leave the state envelope X that d⁺ is computed over (the case's bound.states); the "
                    "certificate, holds or violated, says nothing about a trajectory once it has left X.");
    rep.table({"source", "point", "status", "position RMSE (m)", "max |e| second half (m)", "max tilt (rad)",
               "leaves X (first state, time)"},
              rows);
  }
  rep.heading(2, "Seed Table 5 side by side with ours (nominal point)");
  {
    // cases/paper/table5_stability.csv (SPEC §9 item 6: its λ = 20, k do not match Table 2).
    const fs::path t5 = fs::path(cc.simulation.base_dir).parent_path() / "paper" / "table5_stability.csv";
    struct T5 {
      double lambda, k, lambda_bound, dplus_over_b;
    };
    std::map<int, T5> seed;
    std::error_code ec;
    const bool have_t5 = fs::exists(t5, ec);
    if (have_t5) {
      // A text column (channel) beside numbers.
      const TextCsv csv = read_text_csv(t5.string());
      for (const TextCsv::Row& row : csv.rows) {
        auto col = [&](const std::string& name) { return std::strtod(row.fields[csv.column_index(name)].c_str(), nullptr); };
        for (int k = 0; k < kChannelCount; ++k)
          if (row.fields[0] == kChannelNames[k])
            seed[k] = {col("lambda"), col("k"), col("lambda_bound_1_over_b_kd"), col("k_bound_dplus_over_b")};
      }
    }
    // The seed form with gains (λ, k) against our bounds at p̂.
    auto seed_form = [&](const ChannelCheck& c, double lambda, double k) {
      const double beta = channel_beta(c.channel, nominal), lb = 1.0 / (beta * o.gains[c.channel].kd);
      if (lambda <= lb || k * beta <= c.dplus_lower) return std::string("violated");
      return std::string(lambda > lb && k * beta > c.dplus_upper ? "holds" : "undecided");
    };
    std::vector<std::vector<std::string>> rows;
    json t5_json = json::object();
    const std::string dash = "—";
    for (const ChannelCheck& c : at_nominal.channels) {
      const CertGains& gn = o.gains[c.channel];
      const double beta = channel_beta(c.channel, nominal), lb = 1.0 / (beta * gn.kd);
      const auto it = seed.find(c.channel);
      const bool has = it != seed.end();
      const T5 t = has ? it->second : T5{std::nan(""), std::nan(""), std::nan(""), std::nan("")};
      rows.push_back({std::string(kChannelNames[c.channel]), has ? g(t.lambda) : dash, g(gn.lambda),
                      has ? g(t.lambda_bound) : dash, g(lb), has ? g(t.k) : dash, g(gn.k),
                      has ? g(t.dplus_over_b) : dash,
                      "[" + g(c.dplus_lower / beta) + ", " + g(c.dplus_upper / beta) + "]", seed_form(c, gn.lambda, gn.k),
                      has ? seed_form(c, t.lambda, t.k) : dash});
      if (has)
        t5_json[std::string(kChannelNames[c.channel])] = {
            {"seed", {{"lambda", t.lambda}, {"k", t.k}, {"lambda_bound", t.lambda_bound}, {"dplus_over_beta", t.dplus_over_b}}},
            {"ours", {{"lambda", gn.lambda}, {"k", gn.k}, {"lambda_bound", lb},
                      {"dplus_over_beta", {num(c.dplus_lower / beta), num(c.dplus_upper / beta)}}}},
            {"seed_form_table2_gains", seed_form(c, gn.lambda, gn.k)},
            {"seed_form_table5_values", seed_form(c, t.lambda, t.k)}};
    }
    if (have_t5) doc["seed_table5"] = t5_json;
    rep.table({"channel", "λ: Table 5", "λ: ours (case gains)", "1/(β kd): Table 5", "1/(β kd): ours", "k: Table 5",
               "k: ours (case gains)", "d⁺/β: Table 5", "d⁺/β: ours [lower, upper]", "seed form, case gains",
               "seed form, Table 5's λ and k"},
              rows);
    rep.paragraph(have_t5 ? "Table 5 values as printed by the seed (cases/paper/table5_stability.csv; it has no x, y rows). "
                            "SPEC §9 item 6: Table 5 prints λ = 20 and k = 2.26 … while Table 2's gains are λ = 1–3, "
                            "k = 19–20; both pairs are checked against our bounds at the nominal point. Our d⁺ is "
                            "the rigorous bracket of SPEC §8 over the case's (t, x, u) envelope."
                          : "cases/paper/table5_stability.csv not found next to the case folder; the Table 5 columns "
                            "are empty.");
  }
  rep.heading(2, "Reproduce");
  rep.code("qcd certify " + case_path + " --out " + out_dir);
  write_file_atomic(out_dir + "/certificate.json", doc.dump(2) + "\n");
  write_file_atomic(out_dir + "/report.md", rep.markdown());
  write_file_atomic(out_dir + "/index.html", rep.html());
  const fs::path root = fs::path(out_dir).lexically_normal().parent_path();
  if (fs::exists(root / "reproduction" / "index.html")) write_top_index(root);
  std::printf("%s", cert.BriefReport().c_str());
  if (cert.verdict == Label::holds && runs_leaving > 0)
    std::printf("verdict: holds, envelope violated (%zu of %zu falsification runs leave X)\n", runs_leaving, runs.size());
  for (const auto& [name, m] : margins)
    std::printf("margin (%s): delta %.6g — %s\n", name.c_str(), m.all.delta, box_range_text(m.all.box, o.box).c_str());
  return kExitOk;
}

}  // namespace qcd::app
