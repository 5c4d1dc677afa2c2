// `qcd certify CASE.yaml --out DIR` (issue 8): loads the case, runs
// verify::run_certification (paving, nominal point, margins, falsification
// over P: verify/certification.hpp) and writes DIR/certificate.json (SPEC
// §10), DIR/report.md and DIR/index.html from its Summary. Ctrl-C keeps what
// it has, marked "partial".
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "app/certificate_json.hpp"
#include "app/certify_case.hpp"
#include "app/closed_loop_case.hpp"
#include "app/commands.hpp"
#include "app/csv.hpp"
#include "app/falsify_case.hpp"
#include "app/interrupt.hpp"
#include "app/requirements_case.hpp"
#include "reports/document.hpp"
#include "reports/gnuplot.hpp"
#include "verify/certification.hpp"

namespace qcd::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reports::format_number;
using namespace qcd::verify;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json point_json(const ParamPoint& p, const ParamBox& root) {
  json j = json::object();
  for (int k = 0; k < kParamCount; ++k)
    if (root.upper[k] > root.lower[k]) j[std::string(kParamNames[k])] = p[k];
  return j;
}

std::string g(double v) { return format_number(v, 6); }

/// A falsification point: P's free parameters (box order), then the
/// dimensions searched beyond P that range (T_m, gust heading, offsets).
json run_point_json(const FalsifyOptions& fo, const std::vector<double>& x, const ParamBox& root) {
  json j = point_json(box_point(x), root);
  for (std::size_t k = std::size_t(kParamCount); k < fo.space.size() && k < x.size(); ++k)
    if (fo.space[k].lower < fo.space[k].upper) j[fo.space[k].name()] = x[k];
  return j;
}

/// One violated inequality at its point p (SPEC §8), with both sides; a k
/// witness also with the (t, x, u) where |d_i| reaches its right side and
/// d_i's other coordinates there (bounds.json's names), so that it can be
/// evaluated again.
json witness_json(const Witness& w, const ParamBox& root) {
  json j = {{"point", point_json(w.point, root)}, {"channel", kChannelNames[w.channel]},
            {"inequality", w.inequality},        {"form", kFormNames[w.form]},
            {"lhs", w.lhs},                      {"rhs", w.rhs}};
  if (w.inequality != "k") return j;
  json x = json::object(), u = json::object(), all = json::object();
  for (int st = 0; st < kStateSize; ++st) x[std::string(kStateNames[std::size_t(st)])] = w.coordinates[std::size_t(state_var(st))];
  for (int in = 0; in < kInputSize; ++in) u[std::string(kInputNames[std::size_t(in)])] = w.coordinates[std::size_t(input_var(in))];
  for (int v = 0; v < kVarCount; ++v)
    if (v != kVarT && !(v >= kVarState0 && v < int(kVarInput0) + int(kInputSize)))
      all[std::string(kVarNames[std::size_t(v)])] = w.coordinates[std::size_t(v)];
  j["t"] = w.coordinates[kVarT];
  j["x"] = x;
  j["u"] = u;
  j["coordinates"] = all;
  return j;
}

/// A robustness for the report ("−∞" for a run that diverged first).
std::string rho_text(double v) { return std::isinf(v) ? (v < 0 ? "−∞ (diverged)" : "+∞") : g(v); }

}  // namespace

/// 2-D projections of the paving, each cell coloured by the share of its volume that holds.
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
                 ", " + yn + ")";
    // Axis labels with their units (issue 19: "m" alone read as metres).
    const auto label = [](int k) {
      const std::string unit(kParamUnits[k]);
      return std::string(kParamNames[k]) + (unit.empty() ? "" : " (" + unit + ")");
    };
    plot.xlabel = label(px);
    plot.ylabel = py >= 0 ? label(py) : yn;
    // Each cell of the grid the leaves' edges make in (px, py) (a regular
    // grid when they make too many) is coloured by the share of its physical
    // volume — over all the other dimensions — on which the leaves hold
    // (issue 35: "the worst label wins" drew a box that holds on 73 % all
    // red). A leaf's volume is spread evenly over its rectangle, so the
    // picture's total holding share, Σ hold / Σ physical, is the
    // certificate's holding volume (volume or volume_by_form).
    const double ylo = py >= 0 ? root.lower[py] : 0.0, yhi = py >= 0 ? root.upper[py] : 1.0;
    const auto grid = [&](int k, double lo, double hi) {
      std::vector<double> edges = {lo, hi};
      if (k >= 0)
        for (const CertBox& b : cert.boxes) {
          edges.push_back(b.box.lower[k]);
          edges.push_back(b.box.upper[k]);
        }
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
      constexpr std::size_t kMaxEdges = 65, kRegular = 48;
      if (edges.size() > kMaxEdges) {
        edges.clear();
        for (std::size_t i = 0; i <= kRegular; ++i) edges.push_back(lo + (hi - lo) * double(i) / double(kRegular));
      }
      return edges;
    };
    const std::vector<double> gx = grid(px, root.lower[px], root.upper[px]), gy = grid(py, ylo, yhi);
    const std::size_t nx = gx.size() - 1, ny = gy.size() - 1;
    std::vector<double> physical(nx * ny, 0.0), holding(nx * ny, 0.0);
    bool any_infeasible = false;
    for (const CertBox& b : cert.boxes) {
      const Label l = label_of(b);
      if (l == Label::infeasible) {
        any_infeasible = true;
        continue;
      }
      const double v = b.box.volume_fraction(root);
      const double x0 = b.box.lower[px], x1 = b.box.upper[px];
      const double y0 = py >= 0 ? b.box.lower[py] : ylo, y1 = py >= 0 ? b.box.upper[py] : yhi;
      if (!(v > 0.0) || !(x1 > x0) || !(y1 > y0)) continue;
      // The cells the rectangle meets, and the share of it in each.
      const std::size_t i0 = std::size_t(std::upper_bound(gx.begin(), gx.end(), x0) - gx.begin()) - 1;
      const std::size_t j0 = std::size_t(std::upper_bound(gy.begin(), gy.end(), y0) - gy.begin()) - 1;
      for (std::size_t i = std::min(i0, nx - 1); i < nx && gx[i] < x1; ++i) {
        const double fx = (std::min(x1, gx[i + 1]) - std::max(x0, gx[i])) / (x1 - x0);
        if (fx <= 0.0) continue;
        for (std::size_t j = std::min(j0, ny - 1); j < ny && gy[j] < y1; ++j) {
          const double fy = (std::min(y1, gy[j + 1]) - std::max(y0, gy[j])) / (y1 - y0);
          if (fy <= 0.0) continue;
          physical[i * ny + j] += v * fx * fy;
          if (l == Label::holds) holding[i * ny + j] += v * fx * fy;
        }
      }
    }
    reports::Series cells, empty;
    cells.style = "boxxyerror fs solid 1.0 noborder fc palette";
    cells.using_columns = "1:2:3:4:5:6:7";
    cells.more.resize(5);
    empty.style = "boxxyerror fs solid 1.0 noborder";
    empty.using_columns = "1:2:3:4:5:6";
    empty.more.resize(4);
    empty.color = "#dddddd";
    empty.title = "no physical vehicle";
    std::ostringstream data;  // the drawn numbers, for a reader and the browser test
    data.precision(10);
    double sum_physical = 0.0, sum_holding = 0.0;
    for (std::size_t i = 0; i < nx; ++i)
      for (std::size_t j = 0; j < ny; ++j) {
        const double w = physical[i * ny + j];
        reports::Series& s = w > 0.0 ? cells : empty;
        s.x.push_back(0.5 * (gx[i] + gx[i + 1]));
        s.y.push_back(0.5 * (gy[j] + gy[j + 1]));
        s.more[0].push_back(gx[i]);
        s.more[1].push_back(gx[i + 1]);
        s.more[2].push_back(gy[j]);
        s.more[3].push_back(gy[j + 1]);
        if (w > 0.0) {
          const double share = std::clamp(holding[i * ny + j] / w, 0.0, 1.0);
          cells.more[4].push_back(share);
          sum_physical += w;
          sum_holding += holding[i * ny + j];
          data << gx[i] << ' ' << gx[i + 1] << ' ' << gy[j] << ' ' << gy[j + 1] << ' ' << w << ' ' << share << '\n';
        }
      }
    const double share = sum_physical > 0.0 ? sum_holding / sum_physical : 0.0;
    plot.title += ": holds on " + reports::format_number(100.0 * share, 3) + " %";
    std::ostringstream meta;
    meta.precision(10);
    meta << "<metadata id=\"qcd-paving\" data-form=\"" << (form < 0 ? std::string("selected") : std::string(kFormNames[form]))
         << "\" data-holding-share=\"" << share << "\" data-columns=\"x_lower x_upper y_lower y_upper "
         << "physical_volume_fraction holding_share\">\n" << data.str() << "</metadata>";
    plot.svg_metadata = meta.str();
    std::ostringstream ex;
    ex.precision(17);
    ex << "set xrange [" << root.lower[px] << ":" << root.upper[px] << "]\nset yrange [" << ylo << ":" << yhi << "]\n";
    ex << "set palette defined (0 '#d62728', 0.5 '#f2d04b', 1 '#2ca02c')\nset cbrange [0:1]\n"
          "set cblabel \"share of the cell's volume that holds\" noenhanced\nset colorbox\nset key outside below\n";
    if (py < 0) ex << "unset ytics\n";
    plot.extra = ex.str();
    if (!cells.x.empty()) plot.series.push_back(cells);
    if (!empty.x.empty() && any_infeasible) plot.series.push_back(empty);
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

nlohmann::json certificate_json(const verify::CertificationSummary& sum, const verify::CertificationOptions& co,
                                const std::string& case_path) {
  const CertifyOptions& o = co.paving;
  const Certificate& cert = sum.certificate;
  // certificate.json
  json channels = json::object();
  for (const NominalChannel& n : sum.channels) {
    const ChannelCheck& c = n.check;
    channels[std::string(kChannelNames[c.channel])] = {
        {"lambda", n.gains.lambda},
        {"k", n.gains.k},
        {"kd", n.gains.kd},
        {"beta_nominal", n.beta},
        {"seed_lambda_bound", n.lambda_bound},
        {"dplus_nominal", {{"lower", num(c.dplus_lower)}, {"upper", num(c.dplus_upper)}}},
        {"k_bound_nominal", {{"lower", num(c.dplus_lower / n.beta)}, {"upper", num(c.dplus_upper / n.beta)}}},
        {"seed_form_nominal", label_name(n.seed_form)},
        {"energy_form_nominal", label_name(n.energy_form)},
        {"ultimate_bound_nominal", n.ultimate_bound_stated() ? num(c.ultimate_bound) : json(nullptr)}};
    if (!n.ultimate_bound_stated())
      channels[std::string(kChannelNames[c.channel])]["ultimate_bound_note"] = n.ultimate_bound_note();
  }
  json boxes = json::array();
  for (const CertBox& b : cert.boxes) {
    json j = {{"lower", point_json(b.box.lower, o.box)},
              {"upper", point_json(b.box.upper, o.box)},
              {"label", label_name(b.label)},
              {"seed", label_name(b.form_label[0])},
              {"energy", label_name(b.form_label[1])},
              {"wholly_violated", b.wholly_violated}};
    // Every failing inequality's witness, per form and channel (SPEC §10's
    // `witness` is the first of them).
    if (!b.witnesses.empty()) {
      json all = json::array();
      for (const Witness& w : b.witnesses) all.push_back(witness_json(w, o.box));
      j["witness"] = all.front();
      j["witnesses"] = all;
    }
    boxes.push_back(j);
  }
  json margin = json::object();
  for (const auto& [name, m] : sum.margins) {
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
  margin["tolerance"] = co.margin.tolerance;
  margin["max"] = co.margin.max;
  // Falsification over P (verify/falsify.hpp): every run and each requirement's worst.
  const FalsifySummary& fs_sum = sum.falsification;
  const FalsifyOptions& fo = sum.falsification_options;
  json runs = json::array();
  for (const FalsifyPoint& p : fs_sum.points) {
    json rho = json::object();
    for (std::size_t r = 0; r < fo.requirements.size(); ++r) rho[fo.requirements[r].name] = num(p.robustness[r]);
    runs.push_back({{"source", p.source},
                    {"point", run_point_json(fo, p.x, o.box)},
                    {"diverged", p.status != SimStatus::ok},
                    {"diverged_at", p.status != SimStatus::ok ? json(p.diverged_at) : json(nullptr)},
                    {"robustness", rho},
                    {"left_envelope", p.robustness[sum.envelope_requirement] <= 0.0}});
  }
  json worst = json::object();
  for (std::size_t r = 0; r < fs_sum.requirements.size(); ++r) {
    const RequirementOutcome& q = fs_sum.requirements[r];
    json j = {{"formula", q.formula}, {"worst_robustness", num(q.worst)}, {"counterexample", q.counterexample}};
    if (!std::isfinite(q.worst)) j["worst_robustness_text"] = q.worst < 0 ? "-inf" : "+inf";
    if (!fs_sum.points.empty()) {
      j["point"] = run_point_json(fo, fs_sum.points[q.point].x, o.box);
      j["found_by"] = fs_sum.points[q.point].source;
    }
    worst[q.name] = j;
  }
  const json falsification = {{"requirements", worst},
                              {"runs", runs},
                              {"simulations", fs_sum.simulations},
                              {"jet_simulations", fs_sum.jet_simulations},
                              {"termination", std::string(termination_name(fs_sum.termination))},
                              {"message", fs_sum.message}};
  const json first_exit = sum.first_exit_state.empty()
                              ? json(nullptr)
                              : json({{"state", sum.first_exit_state}, {"t", sum.first_exit_time}});
  // SPEC §8's tilt feasibility over P (null when x and y are not certified).
  json tilt = nullptr;
  if (sum.tilt && sum.tilt->is_valid()) {
    const TiltFeasibility& t = *sum.tilt;
    const auto axis = [](const TiltAxis& a) {
      return json{{"dplus_lower", a.dplus_lower}, {"dplus_upper", a.dplus_upper}, {"k_min", a.k_min},
                  {"necessary", a.necessary}, {"violated", a.violated}, {"gain_room", a.gain_room}};
    };
    tilt = {{"a_g_min", t.a_g_min},
            {"a_max", t.a_max},
            {"margin", co.tilt_margin},
            {"x", axis(t.x)},
            {"y", axis(t.y)},
            {"feasible", t.feasible()},
            {"s_en_limit", std::isfinite(t.s_en_limit) ? json(t.s_en_limit) : json(nullptr)},
            {"binding", t.binding.empty() ? json(nullptr) : json(t.binding)}};
  } else if (sum.tilt) {
    tilt = {{"message", sum.tilt->message}};
  }
  return {{"verdict", sum.verdict()},
              {"verdict_by_form", {{"seed", sum.verdict_text(cert.form_verdict[0])}, {"energy", sum.verdict_text(cert.form_verdict[1])}}},
              {"envelope", {{"falsification_runs", fs_sum.points.size()}, {"runs_leaving", sum.runs_leaving},
                            {"first_exit", first_exit}}},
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
              {"falsification", falsification},
              {"tilt_feasibility", tilt},
              {"partial", sum.partial},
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
              // (the paving is deterministic: width limit and box budgets;
              // the falsification: its simulation budget).
              {"wall_seconds", cert.seconds}};
}

int run_certify(const std::string& case_path, const std::string& out_dir) {
  const CertifyCase cc = load_certify_case(case_path);
  CertificationOptions co = certification_options(cc);
  ensure_output_dir(out_dir);  // after every input is read, before any work
  SigintScope sigint;  // the whole command, its figures included
  co.interrupt = &interrupt_flag();
  co.paving.interrupt = co.interrupt;
  co.paving.progress = [](const CertifyProgress& p) {
    std::fprintf(stderr, "certify: %ld boxes, share of P decided: holds %.1f %%, violated %.1f %%, undecided %.1f %% "
                 "(selected forms together), %.1f s\n", p.boxes, 100.0 * p.holds, 100.0 * p.violated, 100.0 * p.undecided,
                 p.seconds);
  };
  co.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const CertificationSummary sum = run_certification(co);
  if (sum.certificate.boxes.empty()) {
    std::fprintf(stderr, "qcd certify: %s\n", sum.message.c_str());
    return 1;
  }
  if (sum.falsification.status() == Termination::invalid_options)
    std::fprintf(stderr, "certify: no falsification: %s\n", sum.falsification.message.c_str());
  const CertifyOptions& o = co.paving;
  const Certificate& cert = sum.certificate;

  json doc = certificate_json(sum, co, case_path);
  const FalsifySummary& fs_sum = sum.falsification;
  const FalsifyOptions& fo = sum.falsification_options;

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
  std::ostringstream verdict;
  verdict << "Verdict: " << sum.verdict();
  if (cert.verdict == Label::holds) {
    verdict << " — every selected inequality is proved by interval arithmetic on all of P";
    if (sum.runs_leaving > 0)
      verdict << ", but " << sum.runs_leaving << " of " << fs_sum.points.size()
              << " simulated runs leave the state envelope X that d⁺ assumes, so the proof does not cover them";
  } else if (!sum.reasons.empty()) {
    verdict << " — " << sum.reasons_where << " ";
    for (std::size_t i = 0; i < sum.reasons.size(); ++i)
      verdict << (i == 0 ? "" : i + 1 == sum.reasons.size() ? " and " : ", ") << sum.reasons[i];
  }
  verdict << "; over P (" << box_range_text(o.box, o.box) << ") ";
  if (o.seed_form)
    verdict << "the seed form holds on " << pct(cert.volume[0][0]) << " of the volume, is violated on "
            << pct(cert.volume[0][1]) << " and undecided on " << pct(cert.volume[0][2]) << (o.energy_form ? ", " : "");
  if (o.energy_form)
    verdict << "the energy form holds on " << pct(cert.volume[1][0]) << ", is violated on " << pct(cert.volume[1][1])
            << " and undecided on " << pct(cert.volume[1][2]);
  verdict << (sum.partial ? " (PARTIAL: stopped before the paving finished)" : "") << ".";
  rep.paragraph(verdict.str());
  if (sum.tilt && sum.tilt->is_valid()) {
    const TiltFeasibility& t = *sum.tilt;
    std::ostringstream tl;
    tl << "Tilt limit (SPEC §8): the attitude loop delivers at most a_max = a_g,min·tan(max tilt) = "
       << format_number(t.a_max, 4) << " m/s² (a_g,min = " << format_number(t.a_g_min, 4)
       << " m/s² from the input box's smallest thrust); over P, d⁺_x ≤ " << format_number(t.x.dplus_upper, 4)
       << " and d⁺_y ≤ " << format_number(t.y.dplus_upper, 4) << " m/s². ";
    if (t.feasible())
      tl << "Switching gains k_x ≥ " << format_number(t.x.k_min, 4) << ", k_y ≥ " << format_number(t.y.k_min, 4)
         << " fit under the limit";
    else
      tl << t.binding;
    if (std::isfinite(t.s_en_limit)) tl << "; d⁺ < a_max holds for s_en up to " << format_number(t.s_en_limit, 4);
    tl << ". The rest of the x and y laws is not bounded here, so this is the necessary part of the condition.";
    rep.paragraph(tl.str());
  }
  for (const auto& [name, m] : sum.margins) {
    std::string s = "Margin (" + name + " inequalities): " +
                    (m.all.delta > 0.0 ? "certified for " + box_range_text(m.all.box, o.box) : std::string("none: the nominal point is not certified")) +
                    " (δ = " + g(m.all.delta) + (m.all.saturated ? ", the largest δ tried" : "") + ").";
    rep.paragraph(s);
  }
  rep.heading(1, "Per channel at the nominal point");
  {
    std::vector<std::vector<std::string>> rows;
    for (const NominalChannel& n : sum.channels) {
      const ChannelCheck& c = n.check;
      rows.push_back({std::string(kChannelNames[c.channel]), g(n.gains.lambda), g(n.lambda_bound),
                      std::string(label_name(c.lambda.label)), g(n.gains.k), "[" + g(c.dplus_lower / n.beta) + ", " + g(c.dplus_upper / n.beta) + "]",
                      std::string(label_name(c.k.label)),
                      n.ultimate_bound_stated() ? g(c.ultimate_bound) : n.ultimate_bound_note()});
    }
    rep.table({"channel", "λ", "1/(β kd)", "seed λ form", "k", "d⁺/β", "k form (seed k, energy)", "|s| ultimate bound"}, rows);
  }
  rep.paragraph("The energy form (V = ½ kd β λ s² + ½ ṡ²) needs only k > d⁺/β with λ > 0; the seed's λ condition is "
                "not needed for it. The seed's closed loop s̈ = −c s − K sign(ṡ) is an oscillator with Coulomb friction: "
                "it stops anywhere in |s| ≤ (βk + d⁺)/(βλ) (last column), so s need not reach 0; the seed's proof "
                "(V = ½s² + ½ṡ²) does not see this (SPEC §8).");
  if (!sum.margins.empty()) {
    rep.heading(1, "Margins (bisection, tolerance " + g(co.margin.tolerance) + ")");
    std::vector<std::vector<std::string>> rows;
    for (const auto& [name, m] : sum.margins) {
      rows.push_back({name, "all together", g(m.all.delta), box_range_text(m.all.box, o.box)});
      for (const auto& [j, r] : m.per_parameter)
        rows.push_back({name, std::string(kParamNames[j]), g(r.delta) + (r.saturated ? " (max)" : ""), box_range_text(r.box, o.box)});
    }
    rep.table({"inequalities", "parameters", "δ", "certified box"}, rows);
  }
  rep.heading(1, "Paving");
  rep.paragraph(std::to_string(cert.boxes.size()) + " leaves, " + std::to_string(cert.boxes_examined) +
                " boxes examined, " + std::to_string(cert.bound_calls) + " d⁺ computations, " + g(cert.seconds) +
                " s; width limit " + g(o.width_limit) + " of P per dimension.");
  for (const auto& f : plots)
    rep.image(f, "2-D projection of the paving (" + f + "): each cell coloured by the share of its volume, over the "
                 "other parameters, on which the leaves hold (red 0, green 1; the colour bar); the title gives the "
                 "share of all of P, the certificate's holding volume");
  for (const auto& n : notes) rep.paragraph("Projection: " + n + ".");
  rep.heading(1, "Witnesses");
  {
    // One row per (form, channel, inequality): the witness that fails it by
    // the most (largest rhs − lhs), and how many leaves have such a witness
    // (issue 19: the table listed 40 near-identical rows).
    struct Worst {
      const Witness* w = nullptr;
      int leaves = 0;
    };
    std::map<std::tuple<int, int, std::string>, Worst> worst;
    for (const CertBox& b : cert.boxes)
      for (const Witness& w : b.witnesses) {
        Worst& e = worst[{w.form, int(w.channel), w.inequality}];
        ++e.leaves;
        if (!e.w || w.rhs - w.lhs > e.w->rhs - e.w->lhs) e.w = &w;
      }
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, e] : worst)
      rows.push_back({std::string(kFormNames[e.w->form]), std::string(kChannelNames[e.w->channel]), e.w->inequality,
                      box_range_text(ParamBox{e.w->point, e.w->point}, o.box), g(e.w->lhs), g(e.w->rhs),
                      std::to_string(e.leaves)});
    if (rows.empty()) rep.paragraph("No violated inequality was found.");
    else
      rep.table({"form", "channel", "inequality", "worst point", "left side (λ or kβ)", "right side (1/(βkd) or |d|)",
                 "leaves with a witness"},
                rows);
  }
  rep.heading(1, "Falsification (closed-loop simulations over P, SPEC §11)");
  rep.paragraph("The inequalities above are about the Euler channel model with its inputs as applied (SPEC section 8: no "
                "actuator lag enters d+). These simulations fly the case's plant: " +
                plant_description(cc.simulation.vehicle) + ". The search (qcd falsify's: the centre, P's corners, the "
                "paving's witnesses, Sobol points, then gradient descents) looks for the smallest robustness of each "
                "requirement; `envelope` is always among them: its robustness is the scaled distance to the boundary "
                "of the state envelope X that d⁺ is computed over (the case's bound.states), negative once a run has "
                "left X, and the certificate, holds or violated, says nothing about a trajectory once it has left X.");
  if (fs_sum.points.empty()) {
    rep.paragraph(fs_sum.message.empty()
                      ? "No falsification ran (certify.falsification.points: 0 and no margins)."
                      : "No falsification ran: " + fs_sum.message + ".");
  } else {
    std::vector<std::vector<std::string>> rows;
    for (const RequirementOutcome& q : fs_sum.requirements)
      rows.push_back({q.name, q.formula, rho_text(q.worst), q.counterexample ? "yes" : "no",
                      fs_sum.points[q.point].source,
                      box_range_text(ParamBox{box_point(fs_sum.points[q.point].x), box_point(fs_sum.points[q.point].x)}, o.box)});
    rep.table({"requirement", "formula", "worst robustness", "counterexample", "found by", "point"}, rows);
    // Every run (the first 40), with its robustness per requirement.
    std::vector<std::string> header{"source", "point", "status"};
    for (const auto& q : fo.requirements) header.push_back(q.name);
    std::vector<std::vector<std::string>> runs_rows;
    for (const FalsifyPoint& p : fs_sum.points) {
      if (runs_rows.size() >= 40) break;
      const ParamPoint bp = box_point(p.x);
      std::vector<std::string> row{p.source, box_range_text(ParamBox{bp, bp}, o.box),
                                   p.status == SimStatus::ok ? "ok" : "diverged at " + g(p.diverged_at) + " s"};
      for (double v : p.robustness) row.push_back(rho_text(v));
      runs_rows.push_back(row);
    }
    rep.table(header, runs_rows);
    if (fs_sum.points.size() > runs_rows.size())
      rep.paragraph("(" + std::to_string(fs_sum.points.size() - runs_rows.size()) + " more runs in certificate.json.)");
    rep.paragraph(std::to_string(sum.runs_leaving) + " of " + std::to_string(fs_sum.points.size()) +
                  " runs leave X" +
                  (sum.first_exit_state.empty() ? std::string(".")
                                                : "; the worst leaves it first through " + sum.first_exit_state +
                                                      " at t = " + g(sum.first_exit_time) + " s.") +
                  " " + std::to_string(fs_sum.simulations) + " simulations (" + std::to_string(fs_sum.jet_simulations) +
                  " of them Jet passes of the descents), " + g(fs_sum.seconds) + " s.");
  }
  rep.heading(1, "Seed Table 5 side by side with ours (nominal point)");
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
    // The seed form with gains (λ, k) against our bounds at p̂ (verify's NominalChannel).
    auto seed_form = [](const NominalChannel& n, double lambda, double k) {
      return std::string(label_name(n.seed_form_with(lambda, k)));
    };
    std::vector<std::vector<std::string>> rows;
    json t5_json = json::object();
    const std::string dash = "—";
    for (const NominalChannel& n : sum.channels) {
      const ChannelCheck& c = n.check;
      const CertGains& gn = n.gains;
      const double beta = n.beta, lb = n.lambda_bound;
      const auto it = seed.find(c.channel);
      const bool has = it != seed.end();
      const T5 t = has ? it->second : T5{std::nan(""), std::nan(""), std::nan(""), std::nan("")};
      rows.push_back({std::string(kChannelNames[c.channel]), has ? g(t.lambda) : dash, g(gn.lambda),
                      has ? g(t.lambda_bound) : dash, g(lb), has ? g(t.k) : dash, g(gn.k),
                      has ? g(t.dplus_over_b) : dash,
                      "[" + g(c.dplus_lower / beta) + ", " + g(c.dplus_upper / beta) + "]", seed_form(n, gn.lambda, gn.k),
                      has ? seed_form(n, t.lambda, t.k) : dash});
      if (has)
        t5_json[std::string(kChannelNames[c.channel])] = {
            {"seed", {{"lambda", t.lambda}, {"k", t.k}, {"lambda_bound", t.lambda_bound}, {"dplus_over_beta", t.dplus_over_b}}},
            {"ours", {{"lambda", gn.lambda}, {"k", gn.k}, {"lambda_bound", lb},
                      {"dplus_over_beta", {num(c.dplus_lower / beta), num(c.dplus_upper / beta)}}}},
            {"seed_form_table2_gains", seed_form(n, gn.lambda, gn.k)},
            {"seed_form_table5_values", seed_form(n, t.lambda, t.k)}};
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
  rep.heading(1, "Reproduce");
  rep.code("qcd certify " + case_path + " --out " + out_dir);
  write_file_atomic(out_dir + "/certificate.json", doc.dump(2) + "\n");
  rep.navigation(reports::report_navigation(out_dir));
  write_file_atomic(out_dir + "/report.md", rep.markdown());
  write_file_atomic(out_dir + "/index.html", rep.html());
  std::printf("%s", sum.brief_report().c_str());
  return kExitOk;
}

}  // namespace qcd::app
